#include "hmr/process/memory.hpp"

#include <malloc.h>

namespace hmr {

void bound_malloc_arenas() { mallopt(M_ARENA_MAX, 2); }

}  // namespace hmr
