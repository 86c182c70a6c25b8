# The forward model: the index map, form factors (ray casting, hemicubes),
# meshing, radiosity (progressive, hierarchical), the synthetic image, and
# the budget's plan for them.
add_library(lumiere_core_render budget.cpp clusters.cpp form_factor.cpp form_factor_rows.cpp forward.cpp hemicube.cpp
                                hierarchical.cpp index_map.cpp mesh.cpp radiosity.cpp synthetic.cpp)
lumiere_layer(lumiere_core_render core/render lumiere_core_io)
target_link_libraries(lumiere_core_render PRIVATE TBB::tbb)
