#include "tf2_baseline.h"

#include <geometry_msgs/TransformStamped.h>
#include <tf2/buffer_core.h>
#include <tf2/exceptions.h>

namespace framegraph::bench {

struct Tf2Baseline::Impl {
  explicit Impl(double cache_time_s) : core(ros::Duration(cache_time_s)) {}
  tf2::BufferCore core;
};

Tf2Baseline::Tf2Baseline(double cache_time_s) : impl_(std::make_unique<Impl>(cache_time_s)) {}
Tf2Baseline::~Tf2Baseline() = default;

bool Tf2Baseline::Insert(const std::string& parent, const std::string& child, double t_s, const double* p,
                         const double* q) {
  geometry_msgs::TransformStamped m;
  m.header.frame_id = parent;
  m.child_frame_id = child;
  m.header.stamp = ros::Time(t_s);
  m.transform.translation.x = p[0];
  m.transform.translation.y = p[1];
  m.transform.translation.z = p[2];
  m.transform.rotation.w = q[0];
  m.transform.rotation.x = q[1];
  m.transform.rotation.y = q[2];
  m.transform.rotation.z = q[3];
  return impl_->core.setTransform(m, "bench", false);
}

double Tf2Baseline::LookupX(const std::string& target, const std::string& source, double t_s) const {
  const ros::Time t = t_s == 0 ? ros::Time(0) : ros::Time(t_s);
  return impl_->core.lookupTransform(target, source, t).transform.translation.x;
}

bool Tf2Baseline::TryLookup(const std::string& target, const std::string& source, double t_s, double* stamp_s,
                            double* p, double* q, std::string* error) const {
  try {
    const ros::Time t = t_s == 0 ? ros::Time(0) : ros::Time(t_s);
    const geometry_msgs::TransformStamped m = impl_->core.lookupTransform(target, source, t);
    *stamp_s = m.header.stamp.toSec();
    p[0] = m.transform.translation.x;
    p[1] = m.transform.translation.y;
    p[2] = m.transform.translation.z;
    q[0] = m.transform.rotation.w;
    q[1] = m.transform.rotation.x;
    q[2] = m.transform.rotation.y;
    q[3] = m.transform.rotation.z;
    return true;
  } catch (const tf2::TransformException& e) {
    *error = e.what();
    return false;
  }
}

}  // namespace framegraph::bench
