# The onboard module's C interface; onboard_c_api.c compiles the header as C.
enable_language(C)
coadm_add_test(onboard_test.cpp coadm_onboard coadm_rl)
target_sources(onboard_onboard_test PRIVATE onboard_c_api.c)
set_source_files_properties(onboard_c_api.c PROPERTIES COMPILE_OPTIONS "-std=c99;-pedantic-errors;-Werror")
target_compile_definitions(onboard_onboard_test PRIVATE COADM_ONBOARD_LIB="$<TARGET_FILE:coadm_onboard>")
