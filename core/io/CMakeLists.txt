# Formats: images (EXR here; PNG, JPEG, TIFF through the codecs module), the
# OBJ/MTL reader, glTF and PLY through assimp, the bundle and its response curves, materials files.
add_library(lumiere_core_io assimp_reader.cpp bundle.cpp bundle_paths.cpp display.cpp image_io.cpp material_model.cpp
                            materials_file.cpp obj_reader.cpp
                            response.cpp)
lumiere_layer(lumiere_core_io core/io lumiere_core_geometry)
target_link_libraries(lumiere_core_io PRIVATE OpenEXR::OpenEXR ZLIB::ZLIB PkgConfig::ASSIMP)

# OpenImageIO and OpenCV's imgcodecs (about 260 shared libraries in Debian's
# builds), and libjpeg for a JPEG's quantisation tables, in a module that image_io.cpp loads with dlopen at the first image
# that needs it (core/io/image_codecs.h). It is built beside the executable, and
# its path in this build tree is compiled in for the tests and benchmarks.
add_library(lumiere_image_codecs MODULE image_codecs_oiio.cpp)
target_include_directories(lumiere_image_codecs PRIVATE
                           $<TARGET_PROPERTY:lumiere_core_io,INTERFACE_INCLUDE_DIRECTORIES>)
target_link_libraries(lumiere_image_codecs PRIVATE Eigen3::Eigen OpenImageIO::OpenImageIO opencv_core opencv_imgcodecs
                                                   JPEG::JPEG)
set_target_properties(lumiere_image_codecs PROPERTIES
  LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/app
  CXX_VISIBILITY_PRESET hidden)
add_dependencies(lumiere_core_io lumiere_image_codecs)
target_compile_definitions(lumiere_core_io PRIVATE
  LUMIERE_IMAGE_CODECS_BUILD_PATH="$<TARGET_FILE:lumiere_image_codecs>")
