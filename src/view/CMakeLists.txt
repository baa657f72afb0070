# The replay viewer: viewer/ (three.js, bundled by esbuild from the npm
# packages scripts/setup.sh installs; no network at build time) embedded in
# the library, the data it shows, and the loopback server that serves it.
find_program(COADM_NODE node)
set(viewer_src ${PROJECT_SOURCE_DIR}/viewer)
if(NOT COADM_NODE OR NOT EXISTS ${viewer_src}/node_modules/esbuild/package.json
   OR NOT EXISTS ${viewer_src}/node_modules/three/package.json)
  message(FATAL_ERROR "the viewer's npm packages are missing (viewer/node_modules); "
                      "run `bash scripts/setup.sh`, which installs Node.js and runs `npm ci` in viewer/")
endif()
set(viewer_out ${CMAKE_CURRENT_BINARY_DIR}/viewer)
file(GLOB viewer_sources CONFIGURE_DEPENDS ${viewer_src}/src/*)
add_custom_command(
  OUTPUT ${viewer_out}/viewer.js ${viewer_out}/index.html
  COMMAND ${COADM_NODE} ${viewer_src}/build.mjs ${viewer_out}
  DEPENDS ${viewer_sources} ${viewer_src}/build.mjs ${viewer_src}/package-lock.json
  COMMENT "Bundling the viewer (three.js) with esbuild"
  VERBATIM)
add_custom_target(coadm_viewer_bundle DEPENDS ${viewer_out}/viewer.js ${viewer_out}/index.html)

coadm_add_library(view
  SOURCES viewer_data.cpp page.cpp local_server.cpp headless.cpp
  DEPS coadm_sim coadm_metrics coadm_core nlohmann_json::nlohmann_json fmt::fmt)
add_dependencies(coadm_view coadm_viewer_bundle)
target_compile_definitions(coadm_view PRIVATE
  COADM_VIEWER_JS=${viewer_out}/viewer.js COADM_VIEWER_HTML=${viewer_out}/index.html)
set_source_files_properties(page.cpp PROPERTIES
  OBJECT_DEPENDS "${viewer_out}/viewer.js;${viewer_out}/index.html")
