coadm_add_test(coadm_test.cpp coadm_sim)
add_dependencies(cli_coadm_test coadm)
