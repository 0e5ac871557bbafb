# The shared libraries, one folder and one include root each, so that what a layer may use is
# what its target links: an include of a layer it does not link fails to compile
# (docs/architecture.md, "Libraries").
#   core      the allocation model: map, fleet, requests, STN, planning, bids, auction rules,
#             execution, the lifecycle trace record. No middleware, no clock, no threads.
#   messages  the fleet's messages as plain C++ values, and their conversion to the core's types.
#   dds       the transport: Cyclone DDS owners, the IDL types' wire conversion, topics and QoS,
#             the fleet clock.
#   eval      the evaluation: the in-process fleet simulator, allocation policies (hmr-odta and the
#             baselines), the offline reference, the paper's scenarios.
#   process   helpers of every executable: command line, stop signals.
add_subdirectory(core)
add_subdirectory(messages)
add_subdirectory(dds)
add_subdirectory(eval)
add_subdirectory(process)
