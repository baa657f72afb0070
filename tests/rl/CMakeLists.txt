coadm_add_test(train_config_test.cpp coadm_rl)
coadm_add_test(replay/dual_replay_test.cpp coadm_rl)
coadm_add_test(normalizer_test.cpp coadm_rl)
