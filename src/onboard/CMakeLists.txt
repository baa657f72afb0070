# The onboard decision module (DESIGN.md section 6, End): libcoadm_onboard.so
# with the plain C interface include/coadm/onboard.h. Torch-free: it holds its
# own position-independent build of the deployed actor's sources (the
# project's folder libraries are static, built without -fPIC) and exports
# only the coadm_onboard_* functions (hidden visibility), so a program that
# also links coadm_rl sees no duplicate C++ symbols.
set(COADM_ONBOARD_ACTOR_SOURCES
    ${PROJECT_SOURCE_DIR}/src/rl/actor_model.cpp
    ${PROJECT_SOURCE_DIR}/src/rl/bundle.cpp
    ${PROJECT_SOURCE_DIR}/src/rl/normalizer.cpp
    ${PROJECT_SOURCE_DIR}/src/rl/discrete_actions.cpp
    ${PROJECT_SOURCE_DIR}/src/rl/predict/graph.cpp
    ${PROJECT_SOURCE_DIR}/src/rl/predict/predictor_model.cpp
    ${PROJECT_SOURCE_DIR}/src/sim/airframe.cpp
    ${PROJECT_SOURCE_DIR}/src/core/files.cpp
    ${PROJECT_SOURCE_DIR}/src/core/yaml.cpp)
add_library(coadm_onboard SHARED onboard.cpp ${COADM_ONBOARD_ACTOR_SOURCES})
target_include_directories(coadm_onboard
  PUBLIC ${PROJECT_SOURCE_DIR}/include
  PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(coadm_onboard PRIVATE Eigen3::Eigen nlohmann_json::nlohmann_json fmt::fmt yaml-cpp)
target_compile_definitions(coadm_onboard PRIVATE COADM_ONBOARD_BUILD)
set_target_properties(coadm_onboard PROPERTIES
  CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON
  VERSION ${PROJECT_VERSION}
  SOVERSION ${PROJECT_VERSION_MAJOR})
# Every symbol resolved at link time (a missing source fails the build, not
# the first dlopen); the version script keeps libstdc++'s template
# instantiations out of the dynamic symbol table too.
target_link_options(coadm_onboard PRIVATE -Wl,--no-undefined
  -Wl,--version-script=${CMAKE_CURRENT_SOURCE_DIR}/onboard.map)
set_target_properties(coadm_onboard PROPERTIES LINK_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/onboard.map)
coadm_warnings(coadm_onboard)
