// Small RAII owners of Cyclone DDS entities, in the spirit of Cyclone's own C++ binding: every
// owner deletes its entity on destruction (never throwing), is movable and not copyable, and
// every failure is an hmr::dds::Error carrying Cyclone's own text. No Cyclone header is included
// here: entities are held as their 32-bit handles and every message is an hmr::msg value; the
// generated C types and the conversions stay in common/dds/src.
//
// Lifetimes follow Cyclone's: deleting a Participant deletes everything created on it (owners
// left behind become inert: their destructors do nothing harmful, their calls throw Error). A
// Topic may be destroyed as soon as its readers and writers exist.
//
// Topic names and QoS of the fleet's topics: hmr/dds/topics.hpp (make_reader/make_writer).
#pragma once

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <stdexcept>
#include <memory>
#include <string>
#include <vector>

#include "hmr/msg/messages.hpp"

namespace hmr::dds {

// A Cyclone call failed: what() names the call and gives dds_strretcode's text.
class Error : public std::runtime_error {
 public:
  Error(const std::string& what, int code) : std::runtime_error(what), code_(code) {}
  int code() const noexcept { return code_; }  // the DDS_RETCODE_* value, negative

 private:
  int code_;
};

// QoS as a value, turned into a dds_qos_t only when an entity is created. Every policy below is
// always set explicitly, so Cyclone's differing reader and writer defaults never apply. Starting
// point: reliable (100 ms max blocking), volatile, keep-last 1, automatic liveliness with an
// infinite lease, no deadline, unlimited resources, writers do not dispose what they unregister.
class Qos {
 public:
  enum class Reliability { reliable, best_effort };
  enum class Durability { volatile_, transient_local };
  enum class History { keep_last, keep_all };
  struct ResourceLimits {
    std::int32_t max_samples = -1;  // -1: unlimited
    std::int32_t max_instances = -1;
    std::int32_t max_samples_per_instance = -1;
    bool operator==(const ResourceLimits&) const = default;
  };

  // max_blocking: how long a reliable write may wait for room in the writer's buffers.
  Qos& reliable(std::chrono::milliseconds max_blocking = std::chrono::milliseconds(100));
  Qos& best_effort();
  Qos& volatile_();
  Qos& transient_local();  // the writer keeps its history (as deep as keep_last) for readers that join later
  Qos& keep_last(std::int32_t depth);  // per instance
  Qos& keep_all();
  // The writer asserts liveliness implicitly (Cyclone's participant heartbeat); a reader whose
  // writer misses the lease sees its instances become InstanceState::no_writers.
  Qos& liveliness_automatic(std::chrono::milliseconds lease);
  Qos& deadline(std::chrono::milliseconds period);
  Qos& resource_limits(ResourceLimits limits);
  // true: unregistering an instance (also implicitly, by deleting the writer) disposes it.
  Qos& autodispose_unregistered(bool on);
  // Readers and writers match only within the same partition; a reader's name may use
  // wildcards ("robot/*"). Keeps one robot's data off every other robot's wire and wakeups.
  Qos& partition(std::string name);

  Reliability reliability() const noexcept { return reliability_; }
  std::chrono::milliseconds max_blocking() const noexcept { return max_blocking_; }
  Durability durability() const noexcept { return durability_; }
  History history() const noexcept { return history_; }
  std::int32_t history_depth() const noexcept { return depth_; }  // keep_last only
  std::optional<std::chrono::milliseconds> liveliness_lease() const noexcept { return lease_; }  // none: infinite
  std::optional<std::chrono::milliseconds> deadline() const noexcept { return deadline_; }
  ResourceLimits resource_limits() const noexcept { return limits_; }
  bool autodispose_unregistered() const noexcept { return autodispose_; }
  const std::optional<std::string>& partition() const noexcept { return partition_; }  // none: the default ""

  bool operator==(const Qos&) const = default;

 private:
  Reliability reliability_ = Reliability::reliable;
  std::chrono::milliseconds max_blocking_{100};
  Durability durability_ = Durability::volatile_;
  History history_ = History::keep_last;
  std::int32_t depth_ = 1;
  std::optional<std::chrono::milliseconds> lease_;
  std::optional<std::chrono::milliseconds> deadline_;
  ResourceLimits limits_;
  bool autodispose_ = false;
  std::optional<std::string> partition_;
};

namespace detail {

struct Access;  // common/dds/src: reads the handles

// Owns one Cyclone entity handle (a dds_entity_t); 0 means none.
class Entity {
 public:
  Entity(const Entity&) = delete;
  Entity& operator=(const Entity&) = delete;
  Entity(Entity&& other) noexcept : handle_(other.handle_) { other.handle_ = 0; }
  Entity& operator=(Entity&& other) noexcept;
  ~Entity();

 protected:
  Entity() = default;
  explicit Entity(std::int32_t handle) noexcept : handle_(handle) {}
  void destroy() noexcept;  // deletes the entity now (before members it depends on go)

 private:
  friend struct Access;
  std::int32_t handle_ = 0;
};

}  // namespace detail

// One domain participant. Cyclone configures the domain from CYCLONEDDS_URI (deploy/cyclonedds/,
// docs/protocol.md) when the first participant on it is created in the process.
// DDS Security (Cyclone's authentication, access control and crypto plugins): the files of one
// participant's identity and permissions, as deploy/dds-security/make-fleet-credentials.sh
// writes them. docs/security.md, "DDS Security".
struct SecurityFiles {
  std::filesystem::path identity_ca, certificate, private_key, permissions_ca, governance, permissions;
  // The credentials of participant `name` (a robot id, "request_server", "sim_world") in `dir`
  // (make-fleet-credentials.sh's layout: the CAs' certificates and the governance in `dir`, the
  // participant's certificate, key and permissions in dir/name/; or all six flat in `dir`).
  // Throws Error naming the first file missing.
  static SecurityFiles of(const std::filesystem::path& dir, const std::string& name);
};

class Participant : public detail::Entity {
 public:
  explicit Participant(std::uint32_t domain_id);  // Error names the domain; Cyclone logs why on stderr
  // Authenticated with `security`: it meets only participants the same identity CA vouches for,
  // and reads and writes only what its permissions allow (a forbidden writer or reader fails to
  // be created, with Error).
  Participant(std::uint32_t domain_id, const SecurityFiles& security);
  std::uint32_t domain_id() const noexcept { return domain_id_; }

 private:
  std::uint32_t domain_id_;
};

// The participant of process `name` (a robot id, "request_server", "sim_world") on `domain`:
// secured with its credentials in `credentials` (a folder of make-fleet-credentials.sh), plain
// when that is empty.
Participant join_domain(std::uint32_t domain, const std::filesystem::path& credentials, const std::string& name);

// A topic of message type M (any hmr::msg type with a topic, see hmr/dds/topics.hpp). Creating the
// same topic again on a participant is allowed and cheap.
template <class M>
class Topic : public detail::Entity {
 public:
  Topic(Participant& participant, std::string name);
  const std::string& name() const noexcept { return name_; }

 private:
  std::string name_;
};

template <class M>
class Writer : public detail::Entity {
 public:
  Writer(Participant& participant, Topic<M>& topic, const Qos& qos);

  void write(const M& message);
  // write, then unregister: for a message of an instance that is not written again (a bid, a
  // call), so that neither this writer nor any reader keeps the instance once the sample is
  // taken; else every key ever written stays in every matched reader for the writer's life.
  void write_once(const M& message);
  void dispose(const M& message);     // the instance of message's key: readers see disposed
  void unregister(const M& message);  // this writer stops updating the instance (no_writers once no writer is left)
  std::size_t matched_readers() const;
  // Blocks until every matched reliable reader has acknowledged everything written, e.g. before
  // a process exits; false when the timeout passed first.
  bool wait_for_acks(std::chrono::milliseconds timeout);
};

enum class InstanceState { alive, disposed, no_writers };

template <class M>
struct Sample {
  M data;                  // when !valid_data only the key fields are set
  bool valid_data = true;  // false: the sample only reports a change of instance_state
  InstanceState instance_state = InstanceState::alive;
  std::chrono::system_clock::time_point source_timestamp;  // the writer's clock
};

// The part of a reader a WaitSet needs: its "unread data" condition.
class ReaderBase : public detail::Entity {
 public:
  ReaderBase(ReaderBase&& other) noexcept = default;
  ReaderBase& operator=(ReaderBase&& other) noexcept = default;
  std::size_t matched_writers() const;

 protected:
  // What Cyclone calls on its receive thread when data arrives, with the reader's handle and
  // `arg`; set as the reader is created (dds_create_reader), so nothing arrives unnoticed.
  using DataAvailable = void (*)(std::int32_t reader, void* arg);
  ReaderBase(std::int32_t participant, std::int32_t topic, const Qos& qos, DataAvailable on_data = nullptr,
             void* arg = nullptr);
  ~ReaderBase() = default;

 private:
  friend struct detail::Access;
  std::int32_t unread_condition_ = 0;  // a child of the reader: deleted with it
};

template <class M>
class Reader : public ReaderBase {
 public:
  // A data listener, as cyclonedds-cxx's DataReader takes one: called with the valid samples
  // taken as soon as they arrive (a sample that only reports an instance state change is taken
  // and dropped), instead of a WaitSet waking a thread of ours: one hand-off between threads
  // less for each message (with the configs' synchronous delivery). It runs on Cyclone's
  // receive thread, or inside write() when the writer is in this process; it may run before the
  // Reader's constructor has returned and while the Reader is moved, so it must not refer to
  // the Reader (it needs not: it is handed what was taken). It should be quick and never throw
  // (what it throws is logged on stderr and dropped). Destroying the Reader waits for a call in
  // progress; none follows.
  using Listener = std::function<void(std::vector<M> taken)>;

  // No listener: the samples wait in the reader to be taken (or a WaitSet to wake for them).
  Reader(Participant& participant, Topic<M>& topic, const Qos& qos, Listener on_data = {});
  // Keeps only the samples addressed to `addressee` (the `auctioneer` of a Bid or AwardReply, the
  // `robot` of an Offer): Cyclone drops the others before they reach the reader, so they neither
  // wake nor cost the process more than their reception. `topic` must be this reader's own
  // topic entity, made for it.
  Reader(Participant& participant, Topic<M>& topic, const Qos& qos, std::string addressee, Listener on_data = {});
  // Keeps only the samples `keep` accepts, as above; `keep` runs on Cyclone's receive thread and
  // must be pure. A pair of readers with complementary filters splits a topic in two, e.g. what
  // must wake a process at once (listened to) and what it takes when it wakes anyway.
  Reader(Participant& participant, Topic<M>& topic, const Qos& qos, std::function<bool(const M&)> keep,
         Listener on_data = {});
  Reader(Reader&&) noexcept = default;
  Reader& operator=(Reader&&) noexcept = default;
  ~Reader();

  std::vector<M> take();                   // removes everything; returns the valid samples
  std::vector<Sample<M>> take_samples();   // removes everything; also the instance state changes
  std::vector<M> read();                   // the valid samples in the cache, left there (marked read)
  std::vector<Sample<M>> read_samples();

 private:
  // What Cyclone calls back with, on the heap so that it stays put while the Reader moves: the
  // filter's argument (an addressee or `keep`) and the listener.
  struct Callbacks {
    std::optional<std::string> addressee;
    std::function<bool(const M&)> keep;
    Listener on_data;
  };
  Reader(Participant& participant, Topic<M>& topic, const Qos& qos, std::unique_ptr<Callbacks> callbacks);
  std::unique_ptr<Callbacks> callbacks_;  // outlives the reader entity: ~Reader deletes it first
};

// Triggered by hand, from any thread: wakes a WaitSet for shutdown, timers, ... Not from a
// signal handler (Cyclone takes locks there, maybe the very ones the interrupted thread holds):
// block the signals and call trigger() from a thread that sigwait()s for them.
class GuardCondition : public detail::Entity {
 public:
  explicit GuardCondition(Participant& participant);
  void trigger();
  void reset();
  bool triggered() const;
  bool take();  // triggered(), then reset(), atomically
};

// Waits for readers with unread data and triggered guard conditions. attach() returns an id
// (0, 1, 2, ... in attach order) and wait() the ids of the ready ones. Attach from the waiting
// thread, before waiting; only GuardCondition::trigger is meant for other threads. Readers and
// conditions deleted while attached simply drop out.
class WaitSet : public detail::Entity {
 public:
  using Id = std::size_t;

  explicit WaitSet(Participant& participant);
  Id attach(const ReaderBase& reader);  // ready while it holds samples not yet read or taken
  Id attach(const GuardCondition& guard);  // ready while triggered
  // The ids ready now, or as soon as one is, in increasing order; empty when timeout passed first.
  std::vector<Id> wait(std::chrono::milliseconds timeout);

 private:
  Id attached_ = 0;
};

// Every topic type (HMR_MESSAGE_TOPICS): defined once in common/dds/src/entities.cpp.
#define HMR_DDS_EXTERN(M)                \
  extern template class Topic<msg::M>;   \
  extern template class Writer<msg::M>;  \
  extern template class Reader<msg::M>;
HMR_MESSAGE_TOPICS(HMR_DDS_EXTERN)
#undef HMR_DDS_EXTERN

}  // namespace hmr::dds
