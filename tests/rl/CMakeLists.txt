coadm_add_test(train_config_test.cpp coadm_rl)
