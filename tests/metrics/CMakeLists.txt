coadm_add_test(metrics_test.cpp coadm_metrics)
