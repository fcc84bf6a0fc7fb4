// rlfd esf: the elementary safety field of one moving link capsule against one moving obstacle, Eqs. (5)-(11).
#include "args.hpp"
#include "commands.hpp"
#include "summary.hpp"

#include "rlfd/safety/avoidance.hpp"
#include "rlfd/safety/esf.hpp"

#include <string>
#include <vector>

namespace rlfd_cli {
namespace {

const char* esf_status_name(rlfd::EsfStatus s) {
  switch (s) {
    case rlfd::EsfStatus::kOk: return "ok";
    case rlfd::EsfStatus::kPenetration: return "penetration";
    case rlfd::EsfStatus::kCoincident: return "coincident";
    case rlfd::EsfStatus::kInvalidInput: return "invalid_input";
  }
  return "unknown";
}

Eigen::Vector3d vec3(const std::vector<double>& v, std::size_t first) { return {v[first], v[first + 1], v[first + 2]}; }

}  // namespace

int run_esf(const std::vector<std::string>& tokens, std::ostream& out) {
  const Args args("esf", tokens, {"capsule", "velocity-a", "omega", "obstacle", "alpha"}, {"json"});
  if (!args.positionals().empty()) throw UsageError("unexpected argument '" + args.positionals()[0] + "'");
  const std::vector<double> capsule =
      Args::parse_numbers(args.required("capsule"), {"ax", "ay", "az", "bx", "by", "bz", "radius"}, "--capsule");
  const std::vector<double> obstacle =
      Args::parse_numbers(args.required("obstacle"), {"cx", "cy", "cz", "radius", "vx", "vy", "vz"}, "--obstacle");
  const std::vector<double> velocity_a = args.numbers("velocity-a", {"vx", "vy", "vz"}, {0, 0, 0});
  const std::vector<double> omega = args.numbers("omega", {"wx", "wy", "wz"}, {0, 0, 0});
  const double alpha = args.number("alpha", rlfd::AvoidanceParams<double>{}.alpha);
  if (capsule[6] < 0) throw UsageError("--capsule radius must be >= 0, got " + rlfd::format_number(capsule[6]));
  if (obstacle[3] < 0) throw UsageError("--obstacle radius must be >= 0, got " + rlfd::format_number(obstacle[3]));
  if (alpha < 0) throw UsageError("--alpha must be >= 0 (seconds), got " + rlfd::format_number(alpha));

  rlfd::MovingCapsule<double> link;
  link.a = vec3(capsule, 0);
  link.b = vec3(capsule, 3);
  link.radius = capsule[6];
  link.velocity_a = vec3(velocity_a, 0);
  link.omega = vec3(omega, 0);
  rlfd::Obstacle<double> sphere;
  sphere.center = vec3(obstacle, 0);
  sphere.radius = obstacle[3];
  sphere.velocity = vec3(obstacle, 4);
  const rlfd::LinkEsf<double> r = rlfd::link_esf(link, sphere, alpha);

  Summary s;
  s.add("esf", r.esf);
  s.add("s", r.s);
  s.add_list("point", {r.point.x(), r.point.y(), r.point.z()});
  s.add_list("point_velocity", {r.point_velocity.x(), r.point_velocity.y(), r.point_velocity.z()});
  s.add_list("gradient", {r.gradient.x(), r.gradient.y(), r.gradient.z()});
  s.add("distance", r.distance);
  s.add("status", esf_status_name(r.status));
  s.print(out, args.flag("json"));
  return 0;
}

}  // namespace rlfd_cli
