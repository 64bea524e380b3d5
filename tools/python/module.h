// What the files of `import uavcov` share (module.cpp, fleet.cpp): the Python face of a
// scenario, what a Python policy sees, and the policy that asks Python.
#pragma once
#include <pybind11/pybind11.h>

#include <memory>
#include <stdexcept>
#include <string>

#include "commands.h"
#include "uavcov/grid.h"
#include "uavcov/decision.h"
#include "uavcov/scenario.h"

namespace uavcov::pymod {

namespace py = pybind11;

// A scenario as loaded: the file, the overrides in order (as --set takes them), the seed
// override, and the validated result.
struct PyScenario {
  cli::Common common;
  Scenario s;
};

// What a Python policy sees of one case-1 decision (docs/python.md, "Observations").
py::dict observation_of(const DecisionContext& c, const Grid& g, int n);

// A Policy written in Python: case 1's choice is `fn(observation)` (an action 1..9 of A'_i).
// It may be asked on any thread (an agent process's DDS listener): it takes the GIL.
class PyPolicy : public Policy {
 public:
  PyPolicy(std::shared_ptr<py::object> fn, const Grid& g, int agents) : fn_(std::move(fn)), g_(&g), n_(agents) {}
  int select(const DecisionContext& ctx) override {
    py::gil_scoped_acquire gil;
    const int a = (*fn_)(observation_of(ctx, *g_, n_)).cast<int>();
    if (a < 1 || a > kActions || !ctx.restricted.has(a))
      throw std::invalid_argument("the Python policy of agent " + std::to_string(ctx.agent) + " at tick " + std::to_string(ctx.tick) +
                                  ": action " + std::to_string(a) + " is not one of its restricted actions A'_i (its action_mask)");
    return a;
  }

 private:
  std::shared_ptr<py::object> fn_;
  const Grid* g_;
  int n_;
};

// uavcov.dds (fleet.cpp): the fleet's bus as raw samples, for agents whose protocol is written
// in Python, and uavcov.AgentBrain, the agent's decisions and learning.
void bind_fleet(py::module_& m);

}  // namespace uavcov::pymod
