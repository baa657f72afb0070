/* Compiled as C99 with -pedantic-errors -Werror: include/coadm/onboard.h
   stays plain C, and the interface can be driven from C alone. */
#include <stdlib.h>

#include "coadm/onboard.h"

int coadm_onboard_c_fly(const char* path, int agent, int steps, float obs_value, float* action_out);

/* Opens path and decides `steps` times for `agent` on an observation of
   obs_value everywhere, from a reset state; the last action goes to
   action_out. Returns the first failing status, else COADM_ONBOARD_OK. */
int coadm_onboard_c_fly(const char* path, int agent, int steps, float obs_value,
                        float* action_out) {
  char error[256];
  coadm_onboard* module = NULL;
  coadm_onboard_info info;
  float* obs = NULL;
  float* state = NULL;
  int k;
  int rc = coadm_onboard_open(path, &module, error, sizeof error);
  if (rc != COADM_ONBOARD_OK) return rc;
  rc = coadm_onboard_get_info(module, &info);
  if (rc == COADM_ONBOARD_OK) {
    obs = (float*)malloc((size_t)info.obs_dim * sizeof(float));
    state = (float*)malloc((size_t)info.state_size * sizeof(float));
    if (obs == NULL || state == NULL) rc = COADM_ONBOARD_E_INTERNAL;
  }
  if (rc == COADM_ONBOARD_OK) {
    for (k = 0; k < info.obs_dim; ++k) obs[k] = obs_value;
    rc = coadm_onboard_reset(module, state, (size_t)info.state_size);
  }
  for (k = 0; k < steps && rc == COADM_ONBOARD_OK; ++k) {
    rc = coadm_onboard_decide(module, agent, obs, (size_t)info.obs_dim, state,
                              (size_t)info.state_size, action_out, COADM_ONBOARD_ACTION_DIM);
  }
  free(obs);
  free(state);
  coadm_onboard_close(module);
  return rc;
}
