coadm_add_test(collector_test.cpp coadm_dist coadm_rl)
