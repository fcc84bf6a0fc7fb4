#pragma once
// Reading the CLI's input files: data matrices from CSV (optionally a subset of columns) and task frames.

#include "args.hpp"

#include "rlfd/core/task_frame.hpp"
#include "rlfd/io/csv.hpp"

#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace rlfd_cli {

/// Splits "a,b,c" at commas.
inline std::vector<std::string> split_list(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) out.push_back(item);
  return out;
}

/// The table's values as a D×N matrix (one sample per column), all columns or the named ones.
inline Eigen::MatrixXd samples_of(const rlfd::CsvTable& table, const std::vector<std::string>& columns = {}) {
  if (columns.empty()) return table.values.transpose();
  Eigen::MatrixXd out(static_cast<Eigen::Index>(columns.size()), table.values.rows());
  for (std::size_t c = 0; c < columns.size(); ++c) {
    out.row(static_cast<Eigen::Index>(c)) = table.values.col(table.column(columns[c])).transpose();
  }
  return out;
}

/// Names of the selected columns (all when `columns` is empty).
inline std::vector<std::string> names_of(const rlfd::CsvTable& table, const std::vector<std::string>& columns) {
  return columns.empty() ? table.columns : columns;
}

/// Task frames per demonstration from FRAMES.csv: rows `demo,frame,x,y,z,qw,qx,qy,qz` (pose frames of the
/// 8-D layout) or `demo,frame,A11..ADD,b1..bD`. Demos and frames are numbered from 1; every demo must have
/// the same frames 1..P. Returns frames[demo][frame].
inline std::vector<std::vector<rlfd::TaskFrame<double>>> read_frames(const std::string& path, int num_demos, int dim,
                                                                     bool& pose_layout) {
  const rlfd::CsvTable table = rlfd::read_csv(path);
  const Eigen::Index demo_col = table.column("demo"), frame_col = table.column("frame");
  pose_layout = table.values.cols() == 9 && table.columns[2] == "x" && table.columns[5] == "qw";
  const Eigen::Index expected_affine = 2 + dim * dim + dim;
  if (!pose_layout && table.values.cols() != expected_affine) {
    throw std::runtime_error(path + ": expected columns demo,frame,x,y,z,qw,qx,qy,qz or demo,frame,A11..A" +
                             std::to_string(dim) + std::to_string(dim) + ",b1..b" + std::to_string(dim) + " (" +
                             std::to_string(expected_affine) + " columns) for " + std::to_string(dim) +
                             "-D demonstrations");
  }
  if (pose_layout && dim != 8) {
    throw std::runtime_error(path + ": pose frames need demonstrations with the 8 columns t,x,y,z,qw,qx,qy,qz, got " +
                             std::to_string(dim) + " columns");
  }
  std::map<int, std::map<int, rlfd::TaskFrame<double>>> by_demo;
  for (Eigen::Index r = 0; r < table.values.rows(); ++r) {
    const std::string where = path + ":" + std::to_string(table.line_numbers[static_cast<std::size_t>(r)]) + ": ";
    const double demo = table.values(r, demo_col), frame = table.values(r, frame_col);
    if (demo != std::floor(demo) || demo < 1 || demo > num_demos) {
      throw std::runtime_error(where + "demo must be a number 1.." + std::to_string(num_demos) + ", got " +
                               rlfd::format_number(demo));
    }
    if (frame != std::floor(frame) || frame < 1 || frame > 64) {
      throw std::runtime_error(where + "frame must be a whole number 1..64, got " + rlfd::format_number(frame));
    }
    rlfd::TaskFrame<double> f;
    try {
      if (pose_layout) {
        const Eigen::Vector3d p = table.values.block(r, 2, 1, 3).transpose();
        const Eigen::Vector4d q = table.values.block(r, 5, 1, 4).transpose();
        if (std::abs(q.norm() - 1.0) > 1e-6) {
          throw std::invalid_argument("the quaternion has norm " + rlfd::format_number(q.norm()) + ", expected 1");
        }
        f = rlfd::TaskFrame<double>::from_pose(p, q);
      } else {
        Eigen::MatrixXd A(dim, dim);
        for (int i = 0; i < dim; ++i)
          for (int j = 0; j < dim; ++j) A(i, j) = table.values(r, 2 + i * dim + j);
        const Eigen::VectorXd b = table.values.block(r, 2 + dim * dim, 1, dim).transpose();
        f = rlfd::TaskFrame<double>(A, b);
      }
    } catch (const std::invalid_argument& e) {
      throw std::runtime_error(where + e.what());
    }
    auto& frames = by_demo[static_cast<int>(demo)];
    if (frames.count(static_cast<int>(frame))) {
      throw std::runtime_error(where + "demo " + std::to_string(static_cast<int>(demo)) + " frame " +
                               std::to_string(static_cast<int>(frame)) + " is given twice");
    }
    frames.emplace(static_cast<int>(frame), f);
  }
  std::vector<std::vector<rlfd::TaskFrame<double>>> out;
  std::size_t P = 0;
  for (int d = 1; d <= num_demos; ++d) {
    const auto it = by_demo.find(d);
    if (it == by_demo.end()) throw std::runtime_error(path + ": no frames for demo " + std::to_string(d));
    if (d == 1) P = it->second.size();
    if (it->second.size() != P || it->second.rbegin()->first != static_cast<int>(P)) {
      throw std::runtime_error(path + ": demo " + std::to_string(d) + " must have frames 1.." + std::to_string(P) +
                               " like demo 1");
    }
    out.emplace_back();
    for (const auto& [index, frame] : it->second) out.back().push_back(frame);
  }
  return out;
}

}  // namespace rlfd_cli
