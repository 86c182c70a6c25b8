# lumiere_calib: tag detection, registration, the tags' photometric
# reference, and the calibration procedures (intrinsics, the camera response
# from a bracket, the flat field).
add_library(lumiere_calib
  bracket.cpp
  edge_blur.cpp
  flat_field.cpp
  grey_image.cpp
  intrinsics.cpp
  overlay.cpp
  photometric.cpp
  register_bundle.cpp
  registration.cpp
  response_recovery.cpp
  tag_detector.cpp
)
lumiere_layer(lumiere_calib calib lumiere_core)
target_link_libraries(lumiere_calib PRIVATE apriltag::apriltag opencv_core opencv_imgproc opencv_calib3d Ceres::ceres)

lumiere_test(lumiere_calib_test
  SOURCES edge_blur_test.cpp intrinsics_test.cpp photometric_test.cpp registration_test.cpp response_recovery_test.cpp
          tag_detector_test.cpp
  DEPS lumiere_calib opencv_core opencv_imgproc opencv_calib3d)
