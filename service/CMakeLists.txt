# lumiere_service: `lumiere serve`, the appliance's HTTP service and page
# (docs/appliance.md, docs/api.md): cpp-httplib, the preview (TurboJPEG, the
# tag detector), the captures (capture/, a recovery worker process), zip
# archives (libarchive).
set(web_files index.html app.js style.css)
string(REPLACE ";" "," web_list "${web_files}")
set(web_sources)
foreach(f ${web_files})
  list(APPEND web_sources ${CMAKE_CURRENT_SOURCE_DIR}/web/${f})
endforeach()
add_custom_command(
  OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/web_assets.cpp
  COMMAND ${CMAKE_COMMAND} -DOUT=${CMAKE_CURRENT_BINARY_DIR}/web_assets.cpp -DDIR=${CMAKE_CURRENT_SOURCE_DIR}/web
          -DFILES=${web_list} -P ${CMAKE_CURRENT_SOURCE_DIR}/embed.cmake
  DEPENDS ${web_sources} ${CMAKE_CURRENT_SOURCE_DIR}/embed.cmake
  COMMENT "Embedding the service's page"
  VERBATIM)
add_library(lumiere_service access.cpp archive.cpp calibration.cpp jobs.cpp jpeg.cpp preview.cpp routes.cpp server.cpp store.cpp
                            worker.cpp ${CMAKE_CURRENT_BINARY_DIR}/web_assets.cpp)
lumiere_layer(lumiere_service service lumiere_cli)
target_link_libraries(lumiere_service PUBLIC PkgConfig::HTTPLIB PkgConfig::TURBOJPEG PkgConfig::LIBARCHIVE)

# `lumiere serve` runs lumiere-serve beside lumiere (app/serve_command.cpp).
add_executable(lumiere-serve main.cpp)
lumiere_layer(lumiere-serve service lumiere_service)
set_target_properties(lumiere-serve PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/app)

lumiere_test(lumiere_service_test SOURCES access_test.cpp archive_test.cpp jobs_test.cpp jpeg_test.cpp store_test.cpp
             DEPS lumiere_service)

install(FILES lumiere.service DESTINATION lib/systemd/system)
