# lumiere_core: scene, bundle, camera model, images; later radiosity, rendering
# and the inverse. It knows no device and no tag detector (shared/STYLE.md).
add_library(lumiere_core
  base64.cpp
  bracket.cpp
  budget.cpp
  bundle.cpp
  bundle_paths.cpp
  camera.cpp
  display.cpp
  edge_alignment.cpp
  error.cpp
  form_factor.cpp
  form_factor_rows.cpp
  forward.cpp
  hemicube.cpp
  hierarchical.cpp
  image_io.cpp
  index_map.cpp
  inverse.cpp
  ladder.cpp
  json_field.cpp
  materials_file.cpp
  mesh.cpp
  module_loader.cpp
  obj_reader.cpp
  radiometric_check.cpp
  radiosity.cpp
  raycaster.cpp
  response.cpp
  response_recovery.cpp
  flat_field.cpp
  rigid3.cpp
  scene.cpp
  specular.cpp
  synthetic.cpp
  texture.cpp
  unobserved_light.cpp
  text_file.cpp
  usable_mask.cpp
  ward.cpp
)
target_include_directories(lumiere_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(lumiere_core
  PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE OpenEXR::OpenEXR ZLIB::ZLIB TBB::tbb embree Ceres::ceres ${CMAKE_DL_LIBS})

# OpenImageIO and OpenCV's imgcodecs (about 260 shared libraries in Debian's
# builds) in a module that image_io.cpp loads with dlopen at the first image
# that needs it (core/image_codecs.h). It is built beside the executable, and
# its path in this build tree is compiled in for the tests and benchmarks.
add_library(lumiere_image_codecs MODULE image_codecs_oiio.cpp)
target_include_directories(lumiere_image_codecs PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(lumiere_image_codecs PRIVATE OpenImageIO::OpenImageIO opencv_core opencv_imgcodecs)
set_target_properties(lumiere_image_codecs PROPERTIES
  LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/app
  CXX_VISIBILITY_PRESET hidden)
add_dependencies(lumiere_core lumiere_image_codecs)
target_compile_definitions(lumiere_core PRIVATE
  LUMIERE_IMAGE_CODECS_BUILD_PATH="$<TARGET_FILE:lumiere_image_codecs>")

lumiere_test(lumiere_core_test
  SOURCES
    base64_test.cpp
    bundle_test.cpp
    camera_test.cpp
    display_test.cpp
    form_factor_test.cpp
    hierarchical_test.cpp
    image_io_test.cpp
    inverse_test.cpp
    json_field_test.cpp
    obj_reader_test.cpp
    photo_checks_test.cpp
    radiosity_test.cpp
    raycaster_test.cpp
    response_test.cpp
    response_recovery_test.cpp
    rigid3_test.cpp
    scene_test.cpp
    specular_test.cpp
    texture_test.cpp
    usable_mask_test.cpp
    ward_test.cpp
  DEPS lumiere_core OpenImageIO::OpenImageIO opencv_core opencv_calib3d)

# The hemicube form factors (Z-buffer and A-buffer) against closed forms and
# the aliasing test of issue 5.
lumiere_test(lumiere_hemicube_test SOURCES hemicube_test.cpp DEPS lumiere_core)
