# The inverse: diffuse recovery, the specular paths, the Ward BRDF, texture
# maps and the ladder of models.
add_library(lumiere_core_inverse climb.cpp inverse.cpp ladder.cpp rung_fit.cpp specular.cpp texture.cpp ward.cpp
                                 ward_fit.cpp)
lumiere_layer(lumiere_core_inverse core/inverse lumiere_core_render)
target_link_libraries(lumiere_core_inverse PRIVATE TBB::tbb Ceres::ceres)
