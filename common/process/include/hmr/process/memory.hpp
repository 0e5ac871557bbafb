#pragma once

namespace hmr {

// Bounds glibc's malloc arenas to two, for a long-running process with many threads. Cyclone DDS
// runs receive, timed-event, garbage-collection and listener threads, and glibc gives threads
// arenas of their own (up to eight per core), each keeping what was freed into it: in the
// two-hour soak of the 80-robot fleet (docs/performance.md, "Soak") the agents' resident memory
// then grew about three times as fast. Call first thing in main(), before any thread starts.
void bound_malloc_arenas();

}  // namespace hmr
