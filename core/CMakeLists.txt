# lumiere_core: the model of a room and its photo, in concept folders, one
# target each, dependencies pointing one way (docs/architecture.md):
#   base -> geometry -> io -> render -> inverse -> checks
# It knows no device and no tag detector (calib/, capture/).
add_subdirectory(base)
add_subdirectory(geometry)
add_subdirectory(io)
add_subdirectory(render)
add_subdirectory(inverse)
add_subdirectory(checks)

# All of core, for those that use all of it.
add_library(lumiere_core INTERFACE)
lumiere_layer(lumiere_core core/checks lumiere_core_checks)

lumiere_test(lumiere_core_test
  SOURCES
    base/base64_test.cpp
    base/json_field_test.cpp
    base/output_folder_test.cpp
    base/text_file_test.cpp
    geometry/camera_test.cpp
    geometry/raycaster_test.cpp
    geometry/rigid3_test.cpp
    geometry/scene_test.cpp
    geometry/surfaces_test.cpp
    io/assimp_reader_test.cpp
    io/bundle_test.cpp
    io/display_test.cpp
    io/image_io_test.cpp
    io/material_model_test.cpp
    io/obj_reader_test.cpp
    io/response_test.cpp
    render/clusters_test.cpp
    render/form_factor_test.cpp
    render/hierarchical_test.cpp
    render/radiosity_test.cpp
    render/synthetic_test.cpp
    inverse/climb_test.cpp
    inverse/inverse_test.cpp
    inverse/specular_test.cpp
    inverse/texture_test.cpp
    inverse/ward_test.cpp
    checks/photo_checks_test.cpp
    checks/usable_mask_test.cpp
  DEPS lumiere_core OpenImageIO::OpenImageIO opencv_core opencv_calib3d)

# The hemicube form factors (Z-buffer and A-buffer) against closed forms and
# their aliasing.
lumiere_test(lumiere_hemicube_test SOURCES render/hemicube_test.cpp DEPS lumiere_core)
