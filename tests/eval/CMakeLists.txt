coadm_add_test(evaluation_test.cpp coadm_eval)
