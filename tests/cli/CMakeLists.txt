coadm_add_test(coadm_test.cpp coadm_sim)
add_dependencies(cli_coadm_test coadm)
coadm_add_test(fly_test.cpp coadm_rl)
add_dependencies(cli_fly_test coadm)
