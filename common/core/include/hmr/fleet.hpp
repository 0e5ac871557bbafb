// The fleet model: robot classes with the attributes of the paper's Table 1, the request types
// each serves (Tables 2 and 3), efficiency (eq. 5) and the energy constants. Loaded from JSON.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "hmr/distance_table.hpp"
#include "hmr/travel_model.hpp"

namespace hmr {

// Index of a request type (T1..T7 are 0..6 in the shipped fleets).
using TypeId = std::uint8_t;
inline constexpr std::size_t kMaxRequestTypes = 32;  // types of a class are a 32-bit mask

struct RequestType {
  std::string name;         // "T1"
  std::string description;  // "Delivery of supplies"
};

struct RobotClass {
  std::string name;        // "CL0"
  std::string start_dock;  // dock name where its robots start (Table 1 "Starting Point")
  double speed_mps = 0;    // v_RC
  double capacity_kg = 0;  // B_RC
  double initial_energy_j = 0;  // E_RC: also the full-battery energy after charging
  double weight_kg = 0;    // W_RC
  // How long its legs take in this building (corners, the final approach, traffic): what its
  // agents plan with until they have learned it on the floor. {0 s, 1} is the paper's assumption.
  TravelModel travel;
  // What its legs take from the battery over eq. 3 on this floor (stop-and-go, dodging), until its
  // agents have learned it (FloorEnergyEstimator); 1 is the paper's assumption.
  double energy_factor = 1.0;
  int robot_count = 0;     // |R_C|
  std::uint32_t type_mask = 0;  // A_RC as a bit set over TypeId

  bool serves(TypeId type) const { return (type_mask >> type) & 1U; }
  int type_count() const;
};

// Constants of eqs. 2-4 and of charging. See docs/model.md for why these values.
struct EnergyParams {
  double friction_coefficient = 0.02;  // rolling resistance μ (the paper's eq. 3 value)
  double gravity_mps2 = 9.81;
  bool kinetic_term = true;            // ½ M v² per leg (every leg starts from standstill)
  double charging_time_s = 300.0;      // fixed, any dock, several robots at once
};

struct RobotId {
  int cls = 0;    // C
  int index = 0;  // r
  auto operator<=>(const RobotId&) const = default;
  std::string str() const;  // "R<class>_<index>"
  static std::optional<RobotId> parse(std::string_view text);
};

class Fleet {
 public:
  std::string name;
  std::vector<RequestType> types;  // T
  std::vector<RobotClass> classes;  // CL_0 .. CL_{m-1}
  EnergyParams energy;
  // Live fleets only: a hard drop-off is planned to arrive at least this long before its deadline,
  // for the traffic no plan foresees (PlanningOptions::hard_deadline_margin). The paper's: 0.
  double hard_deadline_margin_s = 0.0;

  // Throws ValidationError listing every bad field.
  static Fleet from_json(const nlohmann::json& doc, const std::string& source = "fleet");
  static Fleet load(const std::filesystem::path& path);
  nlohmann::json to_json() const;

  // Start docks must be docks of the map: checked once the map is known.
  void check_against(const DistanceTable& map, const std::string& source = "fleet") const;

  std::optional<TypeId> find_type(std::string_view name) const;
  const RobotClass& robot_class(int cls) const { return classes.at(static_cast<std::size_t>(cls)); }
  // η_RC = |A_RC| / |T| (eq. 5).
  double efficiency(int cls) const;
  std::size_t robot_count() const;
  // Every robot, class by class, index by index: the round-robin order of algorithm 2.
  std::vector<RobotId> robots() const;
  bool contains(RobotId id) const;
};

}  // namespace hmr
