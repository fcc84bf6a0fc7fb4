// `rlfd`: the library on a user's own CSV data. `rlfd --help` lists the subcommands;
// `rlfd <subcommand> --help` explains one. Summaries go to stdout as `name value` lines (or one JSON
// object with --json); errors go to stderr with exit code 1 (bad data) or 2 (bad arguments).

#include "args.hpp"
#include "commands.hpp"

#include "rlfd/version.hpp"

#include <exception>
#include <iostream>
#include <string>
#include <vector>

namespace rlfd_cli {

const std::vector<Command>& commands() {
  static const std::vector<Command> list = {
      {"fk", "forward kinematics of a YuMi arm (tool pose, optional Jacobian)",
       "usage: rlfd fk --arm yumi-left|yumi-right [--geometry urdf|abb] [--frame tcp|tool0] [--jacobian] [--json]\n"
       "               Q1 Q2 Q3 Q4 Q5 Q6 Q7\n"
       "  Joint angles in rad, PHYSICAL order (URDF joint_1, joint_2, joint_7, joint_3, joint_4, joint_5, joint_6).\n"
       "  Prints `position x y z` [m] and `quaternion w x y z` (w >= 0) of the frame in yumi_body; with --jacobian\n"
       "  also `jacobian_row_1 .. jacobian_row_6` (rows vx vy vz wx wy wz, 7 columns, geometric, in yumi_body).\n",
       run_fk},
      {"dtw", "dynamic time warping between two CSV sequences",
       "usage: rlfd dtw A.csv B.csv [--band W] [--weights w1,w2,..] [--pose] [--path OUT.csv] [--json]\n"
       "  Rows are samples; every column is a dimension unless --pose, which reads columns\n"
       "  t,x,y,z,qw,qx,qy,qz and uses the paper's pose cost (Eq. 1) with equal weights.\n"
       "  --weights: per-column weights of the weighted Euclidean cost sqrt(sum w_d (a_d - b_d)^2).\n"
       "  --band: Sakoe-Chiba half-width (widened to the length difference). --path: write the warping path\n"
       "  (columns i,j, 0-based) to OUT.csv. Prints `cost` and `path_length`.\n",
       run_dtw},
      {"align", "choose the reference demonstration and align pose demonstrations (learned DTW weights)",
       "usage: rlfd align --out DIR [--band W] [--max-iterations N] [--json] DEMO.csv ...\n"
       "  Each DEMO.csv has columns t,x,y,z,qw,qx,qy,qz. Runs the learned-weights loop (Eqs. 1-3) and writes\n"
       "  DIR/aligned_<k>.csv (k = 1..number of demos) and DIR/weights.csv (t,alpha,beta).\n"
       "  Prints `reference` (1-based), `similarity_<k>`, `iterations`.\n",
       run_align},
      {"gmm-fit", "fit a Gaussian mixture by EM (K given, or chosen by BIC)",
       "usage: rlfd gmm-fit DATA.csv --components K|auto[:KMIN-KMAX] [--init kmeans|time] [--seed S] [--reg R]\n"
       "                    [--tol T] [--max-iterations N] [--out MODEL] [--json]\n"
       "  Rows of DATA.csv are samples, columns dimensions (with --init time the first column is time).\n"
       "  Prints components, log_likelihood (total, natural log), avg_log_likelihood, bic, iterations, status;\n"
       "  with auto also bic_<K> for every K tried (default range 1-10).\n",
       run_gmm_fit},
      {"tpgmm-fit", "fit a task-parameterized GMM on demonstrations and their frames",
       "usage: rlfd tpgmm-fit --frames FRAMES.csv [--components K|auto[:KMIN-KMAX]] [--seed S] [--reg R]\n"
       "                      [--tol T] [--max-iterations N] --out MODEL [--json] DEMO.csv ...\n"
       "  FRAMES.csv gives per demonstration (1-based, in the order of the DEMO files) and frame either a pose,\n"
       "  columns demo,frame,x,y,z,qw,qx,qy,qz (demos with columns t,x,y,z,qw,qx,qy,qz), or A and b,\n"
       "  columns demo,frame,A11..ADD,b1..bD (row-major A, D = the demo's column count).\n"
       "  Prints as gmm-fit.\n",
       run_tpgmm_fit},
      {"reproduce", "GMR reproduction of a saved TP-GMM for new frames",
       "usage: rlfd reproduce MODEL --frames FRAMES.csv [--steps N | --times T.csv] [--full-cov] --out TRAJ.csv\n"
       "  FRAMES.csv as for tpgmm-fit with demo = 1 (one frame set). The input (time) is the model's first\n"
       "  dimension; --steps N spans the training time range, --times reads a column t.\n"
       "  TRAJ.csv: t, the GMR mean, and the covariance (diagonal, or full row-major with --full-cov).\n",
       run_reproduce},
      {"esf", "elementary safety field of a moving link capsule and a moving obstacle (Eqs. 5-11)",
       "usage: rlfd esf --capsule ax,ay,az,bx,by,bz,radius --obstacle cx,cy,cz,radius,vx,vy,vz\n"
       "                [--velocity-a vx,vy,vz] [--omega wx,wy,wz] [--alpha A] [--json]\n"
       "  The capsule is the segment a-b swept by radius; its point a moves with --velocity-a and it turns with\n"
       "  --omega (a point at s along the axis moves with v_a + omega x (s u)); both default to 0. The obstacle is a\n"
       "  sphere with centre, radius and velocity. Metres, seconds, rad/s, one frame. --alpha is the velocity gain\n"
       "  of Eq. (7) in seconds (default 0.03, the library's AvoidanceParams default).\n"
       "  Prints `esf` (the minimum over the axis, radii subtracted), `s` (its arc length from a), `point x y z`,\n"
       "  `point_velocity vx vy vz`, `gradient gx gy gz` (dESF/dx at the point, velocities fixed), `distance`\n"
       "  (geometric capsule-sphere distance) and `status` (ok, penetration, coincident).\n",
       run_esf},
      {"simulate", "closed-loop kinematic run of the YuMi left arm with the reactive controller and moving obstacles",
       "usage: rlfd simulate MODEL --frames FRAMES.csv --q0 q1,q2,q3,q4,q5,q6,q7 [--obstacles OBSTACLES.csv]\n"
       "                     --dt DT --duration T --out CYCLES.csv [--controller paper|clik-only|no-avoidance] "
       "[--json]\n"
       "  MODEL: a tpgmm model of t,x,y,z,qw,qx,qy,qz with time as input (tpgmm-fit on pose demos); FRAMES.csv as\n"
       "  for reproduce (demo = 1). The YuMi left arm (URDF, TCP) starts at --q0 (rad, physical order, inside the\n"
       "  joint limits) and runs floor(T/DT) cycles at t = 0, DT, ...: qdot = controller.step(t, q, obstacles, DT),\n"
       "  q <- q + qdot DT. OBSTACLES.csv: columns t,id,x,y,z,radius, rows of one id with increasing t; positions\n"
       "  and radii interpolated linearly, the velocity that of the segment; held (zero velocity) before the first\n"
       "  and after the last row. --controller: paper (k-adapted CLIK, Eqs. 15-17; default), clik-only (standard\n"
       "  CLIK with null-space avoidance always), no-avoidance (the task alone).\n"
       "  CYCLES.csv, one row per cycle: t, q1..q7, x,y,z,qw,qx,qy,qz (TCP), xn,yn,zn (target), mode (0 task,\n"
       "  1 null_space, 2 variant, 3 stop), k, esf_min, closest_capsule, closest_obstacle (id), clearance, status.\n"
       "  Prints cycles, min_esf, min_clearance, collisions (cycles with clearance <= 0), final_position_error,\n"
       "  cycles per mode, failed_cycles, step_time_median_us, step_time_max_us.\n",
       run_simulate},
  };
  return list;
}

}  // namespace rlfd_cli

namespace {

void print_usage(std::ostream& out) {
  out << "rlfd " << RLFD_VERSION_MAJOR << '.' << RLFD_VERSION_MINOR << '.' << RLFD_VERSION_PATCH
      << " - reactive learning from demonstration\n\nusage: rlfd <subcommand> [options] [--help]\n\nsubcommands:\n";
  for (const auto& c : rlfd_cli::commands()) {
    out << "  " << c.name << std::string(12 - std::string(c.name).size(), ' ') << c.summary << '\n';
  }
  out << "\nSummaries are `name value` lines on stdout (--json: one JSON object); errors go to stderr.\n";
}

}  // namespace

int main(int argc, char** argv) {
  const std::vector<std::string> tokens(argv + 1, argv + argc);
  if (tokens.empty() || tokens[0] == "--help" || tokens[0] == "-h" || tokens[0] == "help") {
    print_usage(std::cout);
    return tokens.empty() ? 2 : 0;
  }
  if (tokens[0] == "--version") {
    std::cout << "rlfd " << RLFD_VERSION_MAJOR << '.' << RLFD_VERSION_MINOR << '.' << RLFD_VERSION_PATCH << '\n';
    return 0;
  }
  for (const auto& command : rlfd_cli::commands()) {
    if (tokens[0] != command.name) continue;
    const std::vector<std::string> args(tokens.begin() + 1, tokens.end());
    for (const auto& a : args) {
      if (a == "--help" || a == "-h") {
        std::cout << command.help;
        return 0;
      }
    }
    try {
      return command.run(args, std::cout);
    } catch (const rlfd_cli::UsageError& e) {
      std::cerr << "rlfd " << command.name << ": " << e.what() << "\n(see 'rlfd " << command.name << " --help')\n";
      return 2;
    } catch (const std::exception& e) {
      std::cerr << "rlfd " << command.name << ": " << e.what() << '\n';
      return 1;
    }
  }
  std::cerr << "rlfd: unknown subcommand '" << tokens[0] << "' (see 'rlfd --help')\n";
  return 2;
}
