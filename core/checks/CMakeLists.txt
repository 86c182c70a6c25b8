# What the photo says about a measurement's reliability: the usable mask,
# edge alignment, noise and response-curve checks, the unobserved light.
add_library(lumiere_core_checks edge_alignment.cpp radiometric_check.cpp unobserved_light.cpp usable_mask.cpp)
lumiere_layer(lumiere_core_checks core/checks lumiere_core_inverse)
