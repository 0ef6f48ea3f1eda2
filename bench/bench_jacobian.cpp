// The flange's position Jacobian of a six-joint chain: headcal's hc_robot_jacobian against
// Pinocchio's computeJointJacobian on the same chain, in the same run (bench/planner.md, "The
// position Jacobian against Pinocchio"). Built only when Pinocchio is found (bench/CMakeLists.txt).
//
//   build/bench_jacobian [config] [jacobians per round] [rounds]
//
// The chain is the config's DH chain (default examples/arm6.conf) written as Pinocchio revolute-z
// joints: joint i's placement is the previous link's Tz(d) Tx(a) Rx(alpha) times Rz(theta_i),
// and the last joint's origin is moved along its own axis by d_n onto the flange, so that
// Pinocchio's joint n origin is headcal's flange. Both see the same 1024 random joint vectors.
#include <headcal/hc_config.h>
#include <headcal/hc_kin.h>

#include <pinocchio/multibody.hpp>
#include <pinocchio/algorithm/jacobian.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <time.h>
#include <vector>

namespace
{

double now()
{
	struct timespec ts;
	clock_gettime(CLOCK_MONOTONIC, &ts);
	return ts.tv_sec + ts.tv_nsec * 1e-9;
}

pinocchio::SE3 rz(double a)
{
	return pinocchio::SE3(Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()).toRotationMatrix(),
			      Eigen::Vector3d::Zero());
}

pinocchio::SE3 link(const struct hc_joint &j)
{
	// Tz(d) Tx(a) Rx(alpha)
	return pinocchio::SE3(
	    Eigen::AngleAxisd(j.alpha, Eigen::Vector3d::UnitX()).toRotationMatrix(),
	    Eigen::Vector3d(j.a, 0.0, j.d));
}

} // namespace

int main(int argc, char **argv)
{
	const char *path = argc > 1 ? argv[1] : HEADCAL_SOURCE_DIR "/examples/arm6.conf";
	const long per = argc > 2 ? std::atol(argv[2]) : 200000;
	const int rounds = argc > 3 ? std::atoi(argv[3]) : 7;
	struct hc_config c;
	struct hc_error err = {};
	if (hc_config_load(path, &c, &err) < 0) {
		std::fprintf(stderr, "%s\n", err.msg);
		return 1;
	}
	const struct hc_robot *r = &c.robot;
	const int n = r->n_joints;
	if (r->kind != HC_KIN_DH) {
		std::fprintf(stderr, "%s: a DH chain is needed\n", path);
		return 1;
	}

	pinocchio::Model model;
	pinocchio::JointIndex parent = 0;
	pinocchio::SE3 tail = pinocchio::SE3::Identity();
	for (int i = 0; i < n; i++) {
		pinocchio::SE3 place = tail * rz(r->joint[i].theta);
		if (i == n - 1) // onto the flange: o_{n-1} + d_n z_{n-1}
			place = tail *
				pinocchio::SE3(Eigen::Matrix3d::Identity(),
					       Eigen::Vector3d(0, 0, r->joint[i].d)) *
				rz(r->joint[i].theta);
		parent = model.addJoint(parent, pinocchio::JointModelRZ(), place,
					"joint" + std::to_string(i + 1));
		tail = link(r->joint[i]);
	}
	pinocchio::Data data(model);

	const int NQ = 1024;
	std::mt19937_64 rng(1);
	std::vector<Eigen::VectorXd> qs(NQ, Eigen::VectorXd(n));
	for (auto &q : qs)
		for (int k = 0; k < n; k++)
			q[k] = std::uniform_real_distribution<double>(-M_PI, M_PI)(rng);

	// the same numbers: Pinocchio's world-aligned linear rows against headcal's
	double dmax = 0.0;
	pinocchio::Data::Matrix6x J6(6, n);
	for (const auto &q : qs) {
		double J[3 * HC_MAX_JOINTS];
		hc_robot_jacobian(r, q.data(), J);
		J6.setZero();
		pinocchio::computeJointJacobians(model, data, q);
		pinocchio::getJointJacobian(model, data, (pinocchio::JointIndex)n,
					    pinocchio::LOCAL_WORLD_ALIGNED, J6);
		for (int k = 0; k < n; k++)
			for (int a = 0; a < 3; a++)
				dmax = std::max(dmax, std::fabs(J[3 * k + a] - J6(a, k)));
	}

	double best_hc = HUGE_VAL, best_pin = HUGE_VAL, best_pins = HUGE_VAL, sink = 0.0;
	for (int round = 0; round < rounds; round++) {
		double t0 = now();
		for (long i = 0; i < per; i++) {
			double J[3 * HC_MAX_JOINTS];
			hc_robot_jacobian(r, qs[(size_t)(i % NQ)].data(), J);
			sink += J[3 * (i % n)];
		}
		best_hc = std::min(best_hc, (now() - t0) / per);
		t0 = now();
		for (long i = 0; i < per; i++) {
			pinocchio::computeJointJacobian(model, data, qs[(size_t)(i % NQ)],
							(pinocchio::JointIndex)n, J6);
			sink += J6(0, i % n);
		}
		best_pin = std::min(best_pin, (now() - t0) / per);
		t0 = now();
		for (long i = 0; i < per; i++) {
			pinocchio::computeJointJacobians(model, data, qs[(size_t)(i % NQ)]);
			pinocchio::getJointJacobian(model, data, (pinocchio::JointIndex)n,
						    pinocchio::LOCAL_WORLD_ALIGNED, J6);
			sink += J6(0, i % n);
		}
		best_pins = std::min(best_pins, (now() - t0) / per);
	}
	std::printf("%s (%d joints), best of %d rounds of %ld Jacobians each:\n", r->name, n,
		    rounds, per);
	std::printf("  headcal hc_robot_jacobian (3 x %d, world frame):   %.1f ns\n", n,
		    best_hc * 1e9);
	std::printf("  Pinocchio computeJointJacobian (6 x %d, local):   %.1f ns  (headcal / "
		    "Pinocchio = %.2f)\n",
		    n, best_pin * 1e9, best_hc / best_pin);
	std::printf(
	    "  Pinocchio computeJointJacobians + getJointJacobian (world-aligned): %.1f ns  "
	    "(headcal / Pinocchio = %.2f)\n",
	    best_pins * 1e9, best_hc / best_pins);
	std::printf("  largest difference of the 3 x %d position rows over %d poses: %.2g m\n", n,
		    NQ, dmax);
	return sink == 12345.678 ? 2 : 0;
}
