# lumiere_pipeline: the typed entry points every front end calls (the CLI
# now, a service later): recover, render, export, calibrate, info. Nothing
# here prints.
add_library(lumiere_pipeline calibrate.cpp export.cpp info.cpp materials_json.cpp recover.cpp render.cpp
                             stopwatch.cpp)
lumiere_layer(lumiere_pipeline pipeline lumiere_calib lumiere_capture lumiere_report lumiere_export)
