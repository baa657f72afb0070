coadm_add_test(collector_test.cpp coadm_dist coadm_rl)
coadm_add_test(wire_test.cpp coadm_dist coadm_wire_proto)
# Starts its own redis-server on 127.0.0.1 (tests/support/redis_server.hpp).
coadm_add_test(redis_transport_test.cpp coadm_dist coadm_wire_proto)
# coadm launch end to end with SIGKILLed edges, cloud and broker (3 cloud
# cycles here; scripts/soak.sh runs 20).
coadm_add_test(launch_faults_test.cpp coadm_rl)
add_dependencies(dist_launch_faults_test coadm)
coadm_add_test(dist_cli_test.cpp coadm_dist)
add_dependencies(dist_dist_cli_test coadm)
