# lumiere_calib: tag detection, registration, radiometric calibration.
add_library(lumiere_calib
  edge_blur.cpp
  grey_image.cpp
  intrinsics.cpp
  overlay.cpp
  photometric.cpp
  register_bundle.cpp
  registration.cpp
  tag_detector.cpp
)
target_include_directories(lumiere_calib PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(lumiere_calib
  PUBLIC lumiere_core
  PRIVATE apriltag::apriltag opencv_core opencv_imgproc opencv_calib3d Ceres::ceres)

lumiere_test(lumiere_calib_test
  SOURCES edge_blur_test.cpp intrinsics_test.cpp registration_test.cpp tag_detector_test.cpp
  DEPS lumiere_calib opencv_core opencv_imgproc opencv_calib3d)
