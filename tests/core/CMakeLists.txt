coadm_add_test(rng_test.cpp coadm_core)
coadm_add_test(yaml_test.cpp coadm_core)
coadm_add_test(thread_pool_test.cpp coadm_core)
coadm_add_test(files_test.cpp coadm_core)
