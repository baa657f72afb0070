# The split of training across roles (DESIGN.md section 6): the edge's
# collector (vectorized worlds, batched actor and predictor inference,
# sequences), the experience/policy transports between edge and cloud
# (in-process, and Redis through libhiredis), and the protocol's messages
# (wire.proto, protobuf). Torch-free; the collector's types stay in namespace
# coadm::rl, the distributed protocol is coadm::dist.
find_package(Protobuf REQUIRED)
pkg_check_modules(HIREDIS REQUIRED IMPORTED_TARGET hiredis)

# The generated code of the one schema file, in its own target so that
# protobuf's headers reach wire.cpp only.
add_library(coadm_wire_proto STATIC)
protobuf_generate(TARGET coadm_wire_proto LANGUAGE cpp
                  PROTOS ${CMAKE_CURRENT_SOURCE_DIR}/wire.proto
                  IMPORT_DIRS ${PROJECT_SOURCE_DIR}/src
                  PROTOC_OUT_DIR ${CMAKE_CURRENT_BINARY_DIR}/gen)
target_include_directories(coadm_wire_proto PUBLIC ${CMAKE_CURRENT_BINARY_DIR}/gen)
target_link_libraries(coadm_wire_proto PUBLIC protobuf::libprotobuf)
set_target_properties(coadm_wire_proto PROPERTIES POSITION_INDEPENDENT_CODE ON)

coadm_add_library(dist
  SOURCES transport.cpp collector.cpp wire.cpp redis.cpp redis_transport.cpp
  DEPS coadm_rl coadm_sim Threads::Threads fmt::fmt spdlog::spdlog)
target_link_libraries(coadm_dist PRIVATE coadm_wire_proto PkgConfig::HIREDIS)
