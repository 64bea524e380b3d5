// What may be put between a fleet process and its transport from outside the process's own
// code: a lossy or failing transport, a discovery that hangs, an observer of the role's
// protocol steps. The roles hold no test hooks: the fleet's tests (tests/roles_under_test.cpp,
// run through `launch --wrap`) and tools give these interfaces; a plain process has none
// (docs/architecture.md, "Testing a fleet"). Every member may be null.
#pragma once
#include <cstdint>
#include <string>

#include <uavcov.h>

namespace uavcov::dds {

struct TopicSpec;

// Decides, for each sample a process writes, whether it is sent (false: lost in transport,
// as a network that drops it would).
class SendFilter {
 public:
  virtual ~SendFilter() = default;
  virtual bool pass(const TopicSpec& topic, int index, const msg::Stamp& stamp) = 0;
};

// How a process's start-up checks see the others (Bus::check_start, Bus::ready): a peer
// hidden ("uavcov world") looks as if its endpoints never matched ours and, with DDS
// Security, as if its handshake never completed: the Fast DDS 2.9.1 races the start-up
// watches for.
class DiscoveryView {
 public:
  virtual ~DiscoveryView() = default;
  virtual bool hides(const std::string& participant) const = 0;
};

// The protocol steps of a role, as they happen (on the role's own thread).
class RoleEvents {
 public:
  virtual ~RoleEvents() = default;
  // An agent received the episodic reward of `episode`, before it learns from it.
  virtual void reward(int agent, std::uint32_t episode) {
    (void)agent;
    (void)episode;
  }
  // The role's run is over; it ends when this returns.
  virtual void run_over(const std::string& role) { (void)role; }
};

struct Seams {
  SendFilter* send = nullptr;
  const DiscoveryView* discovery = nullptr;
  RoleEvents* events = nullptr;
};

}  // namespace uavcov::dds
