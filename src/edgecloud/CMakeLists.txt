# The end-edge-cloud roles of training (DESIGN.md section 6), namespace
# coadm::edgecloud: the edge's collector (vectorized worlds, batched actor and
# predictor inference, sequences), the experience/policy transports between
# edge and cloud (in-process, and Redis through libhiredis), the protocol's
# messages (wire.proto, protobuf), and the training job that composes them
# with a cloud learner (trainer.hpp: `coadm train` and `coadm cloud`).
# Torch-free headers; the learners come from coadm_rl_learn.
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

# The protocol's encoders and validating decoders alone (torch- and
# Redis-free), so that the fuzz targets (fuzz/) link only them.
coadm_add_library(wire SOURCES wire.cpp DEPS coadm_rl coadm_sim fmt::fmt)
target_link_libraries(coadm_wire PRIVATE coadm_wire_proto)

coadm_add_library(edgecloud
  SOURCES transport.cpp collector.cpp redis.cpp redis_transport.cpp trainer.cpp train_logs.cpp
          checkpoint.cpp launch.cpp
  DEPS coadm_wire coadm_rl_learn coadm_rl coadm_sim coadm_metrics Threads::Threads fmt::fmt spdlog::spdlog)
target_link_libraries(coadm_edgecloud PRIVATE coadm_wire_proto PkgConfig::HIREDIS)
