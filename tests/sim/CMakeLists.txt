foreach(t multirotor fixedwing config scenario world trajectory vec_env formation observation reward golden)
  coadm_add_test(${t}_test.cpp coadm_sim)
endforeach()
