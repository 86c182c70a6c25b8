# lumiere_export: the recovered materials for renderers, engines and AR:
# the material mappings, glTF 2.0, OBJ + MTL, JSON, per-object maps.
add_library(lumiere_export export_material.cpp gltf.cpp maps.cpp obj.cpp textures.cpp)
lumiere_layer(lumiere_export export lumiere_core)

lumiere_test(lumiere_export_test SOURCES exporters_test.cpp DEPS lumiere_export)
