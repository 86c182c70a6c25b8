# lumiere_capture: the appliance's eyes (frame sources: V4L2, libcamera, replay).
add_library(lumiere_capture
  backends.cpp
  capture_session.cpp
  devices.cpp
  exposure_confirmation.cpp
  pixel_format.cpp
  replay_source.cpp
  v4l2_device.cpp
  v4l2_source.cpp
)
lumiere_layer(lumiere_capture capture lumiere_core)
target_link_libraries(lumiere_capture PRIVATE PkgConfig::V4L2 nlohmann_json::nlohmann_json)
target_compile_definitions(lumiere_capture PRIVATE LUMIERE_V4L2_VERSION="${V4L2_VERSION}")
if(LIBCAMERA_FOUND)
  # libcamera (with LTTng, GnuTLS, udev) in a module that libcamera_loader.cpp
  # loads with dlopen at the first camera call (capture/libcamera_module.h),
  # beside the executable; its path in this build tree is compiled in for the
  # tests. It holds its own copy of the small helpers the source uses.
  add_library(lumiere_libcamera MODULE libcamera_source.cpp exposure_confirmation.cpp pixel_format.cpp)
  target_include_directories(lumiere_libcamera PRIVATE
                             $<TARGET_PROPERTY:lumiere_capture,INTERFACE_INCLUDE_DIRECTORIES>)
  target_link_libraries(lumiere_libcamera PRIVATE PkgConfig::LIBCAMERA Eigen3::Eigen nlohmann_json::nlohmann_json)
  set_target_properties(lumiere_libcamera PROPERTIES
    LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/app
    CXX_VISIBILITY_PRESET hidden)
  add_dependencies(lumiere_capture lumiere_libcamera)
  target_sources(lumiere_capture PRIVATE libcamera_loader.cpp)
  target_compile_definitions(lumiere_capture PRIVATE
    LUMIERE_LIBCAMERA_MODULE_BUILD_PATH="$<TARGET_FILE:lumiere_libcamera>")
  target_compile_definitions(lumiere_capture PUBLIC LUMIERE_HAVE_LIBCAMERA=1)
  message(STATUS "libcamera ${LIBCAMERA_VERSION}: the libcamera back end is built")
else()
  message(STATUS "libcamera not found (or LUMIERE_WITH_LIBCAMERA=OFF): lumiere builds without it")
endif()

lumiere_test(lumiere_capture_test
  SOURCES backends_test.cpp exposure_confirmation_test.cpp fake_v4l2_device.cpp libcamera_source_test.cpp
          pixel_format_test.cpp v4l2_source_test.cpp
  DEPS lumiere_capture opencv_core opencv_imgcodecs)
if(TARGET lumiere_capture_test AND LIBCAMERA_FOUND)
  target_compile_definitions(lumiere_capture_test PRIVATE LUMIERE_LIBCAMERA_BUILD_VERSION="${LIBCAMERA_VERSION}")
endif()
