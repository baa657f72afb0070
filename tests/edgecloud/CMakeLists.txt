coadm_add_test(collector_test.cpp coadm_edgecloud coadm_rl)
coadm_add_test(wire_test.cpp coadm_edgecloud coadm_wire_proto)
# Starts its own redis-server on 127.0.0.1 (tests/support/redis_server.hpp).
coadm_add_test(redis_transport_test.cpp coadm_edgecloud coadm_wire_proto)
# coadm launch end to end with SIGKILLed edges, cloud and broker (3 cloud
# cycles here; scripts/soak.sh runs 20).
coadm_add_test(launch_faults_test.cpp coadm_rl)
add_dependencies(edgecloud_launch_faults_test coadm)
coadm_add_test(cli_test.cpp coadm_edgecloud)
add_dependencies(edgecloud_cli_test coadm)
# A run's checkpoint: round trip and refusals.
coadm_add_test(checkpoint_test.cpp coadm_edgecloud)
target_precompile_headers(edgecloud_checkpoint_test REUSE_FROM coadm_rl_nets)
# The training job (`coadm train`): logs, checkpoints, resume, the in-process roles.
coadm_add_test(train_test.cpp coadm_edgecloud)
target_precompile_headers(edgecloud_train_test REUSE_FROM coadm_rl_nets)
