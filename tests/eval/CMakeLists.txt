coadm_add_test(evaluation_test.cpp coadm_eval)
coadm_add_test(experiment_test.cpp coadm_eval)
