// Precompiled header of the libtorch translation units (rl/nets only; the
// simulator never sees torch).
#pragma once
#include <torch/torch.h>
