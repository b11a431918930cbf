// What the partitioner and renderer need from the other ranks, as an interface:
// comm/ implements it with MPI, and SerialCollective is the one-rank case, so
// the serial path and the unit tests run without mpiexec.
#pragma once
#include <span>
#include <vector>

namespace tetvr {

class Collective {
 public:
  virtual ~Collective() = default;
  virtual int rank() const = 0;
  virtual int size() const = 0;
  virtual void allreduceSum(std::span<double> v) = 0;
  virtual void allreduceMin(std::span<double> v) = 0;
  virtual void allreduceMax(std::span<double> v) = 0;
  // Root receives every rank's values in rank order (values.size() each).
  virtual std::vector<double> gather(std::span<const double> values, int root) = 0;
  virtual void broadcast(std::span<double> v, int root) = 0;
  virtual void barrier() = 0;
};

class SerialCollective final : public Collective {
 public:
  int rank() const override { return 0; }
  int size() const override { return 1; }
  void allreduceSum(std::span<double>) override {}
  void allreduceMin(std::span<double>) override {}
  void allreduceMax(std::span<double>) override {}
  std::vector<double> gather(std::span<const double> v, int) override { return {v.begin(), v.end()}; }
  void broadcast(std::span<double>, int) override {}
  void barrier() override {}
};

}  // namespace tetvr
