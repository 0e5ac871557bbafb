// Uses the core's map, fleet and planner, so their code is linked in.
#include <iostream>

#include "hmr/fleet.hpp"
#include "hmr/map.hpp"
#include "hmr/planner.hpp"

int main(int argc, char** argv) {
  if (argc != 3) return 2;
  const hmr::Map map = hmr::Map::load(argv[1]);
  const hmr::Fleet fleet = hmr::Fleet::load(argv[2]);
  fleet.check_against(map.distances(), argv[2]);
  std::cout << map.distances().size() << " locations, " << fleet.robots().size() << " robots\n";
  return 0;
}
