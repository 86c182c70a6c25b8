# Errors and warnings, files (whole reads, atomic writes, staged folders),
# JSON fields, base64, clocks, module loading.
add_library(lumiere_core_base base64.cpp error.cpp format.cpp interrupt.cpp json_field.cpp module_loader.cpp notice.cpp output_folder.cpp
                                   text_file.cpp)
lumiere_layer(lumiere_core_base core/base)
target_link_libraries(lumiere_core_base PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json PRIVATE ${CMAKE_DL_LIBS})
target_compile_definitions(lumiere_core_base PUBLIC LUMIERE_VERSION="${PROJECT_VERSION}")  # core/base/version.h
