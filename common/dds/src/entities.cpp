#include "hmr/dds/entities.hpp"

#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/stat.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <type_traits>

#include "wire.hpp"

namespace hmr::dds {

static_assert(std::is_same_v<dds_entity_t, std::int32_t>, "hmr/dds/entities.hpp holds entities as std::int32_t");

namespace detail {

struct Access {
  static dds_entity_t handle(const Entity& e) noexcept { return e.handle_; }
  static dds_entity_t condition(const ReaderBase& r) noexcept { return r.unread_condition_; }
};

}  // namespace detail

namespace {

using detail::Access;
using detail::CSample;
using detail::Wire;

// Cyclone returns negative DDS_RETCODE_* values (also as entity handles) on failure.
template <class T>
T check(T rc, const char* call) {
  if (rc < 0) throw Error(std::string(call) + ": " + dds_strretcode(static_cast<dds_return_t>(rc)), rc);
  return rc;
}

dds_duration_t to_duration(std::chrono::milliseconds ms) { return DDS_MSECS(std::max<std::int64_t>(ms.count(), 0)); }

struct QosDeleter {
  void operator()(dds_qos_t* q) const noexcept { dds_delete_qos(q); }
};
using QosPtr = std::unique_ptr<dds_qos_t, QosDeleter>;

enum class EntityKind { reader, writer };

QosPtr to_dds(const Qos& qos, EntityKind kind) {
  QosPtr q(dds_create_qos());
  if (qos.reliability() == Qos::Reliability::reliable)
    dds_qset_reliability(q.get(), DDS_RELIABILITY_RELIABLE, to_duration(qos.max_blocking()));
  else
    dds_qset_reliability(q.get(), DDS_RELIABILITY_BEST_EFFORT, 0);
  dds_qset_durability(q.get(), qos.durability() == Qos::Durability::transient_local ? DDS_DURABILITY_TRANSIENT_LOCAL
                                                                                     : DDS_DURABILITY_VOLATILE);
  if (qos.history() == Qos::History::keep_last)
    dds_qset_history(q.get(), DDS_HISTORY_KEEP_LAST, qos.history_depth());
  else
    dds_qset_history(q.get(), DDS_HISTORY_KEEP_ALL, DDS_LENGTH_UNLIMITED);
  const auto lease = qos.liveliness_lease();
  dds_qset_liveliness(q.get(), DDS_LIVELINESS_AUTOMATIC, lease ? to_duration(*lease) : DDS_INFINITY);
  const auto deadline = qos.deadline();
  dds_qset_deadline(q.get(), deadline ? to_duration(*deadline) : DDS_INFINITY);
  const auto limits = qos.resource_limits();
  dds_qset_resource_limits(q.get(), limits.max_samples, limits.max_instances, limits.max_samples_per_instance);
  // A publisher/subscriber policy; Cyclone takes it on the reader or writer itself too.
  if (const auto& partition = qos.partition()) dds_qset_partition1(q.get(), partition->c_str());
  if (kind == EntityKind::writer) {
    dds_qset_writer_data_lifecycle(q.get(), qos.autodispose_unregistered());
    // What a transient-local writer keeps for late joiners is its durability-service history
    // (default: keep-last 1), not its history: make it the same.
    if (qos.history() == Qos::History::keep_last)
      dds_qset_durability_service(q.get(), 0, DDS_HISTORY_KEEP_LAST, qos.history_depth(), DDS_LENGTH_UNLIMITED,
                                  DDS_LENGTH_UNLIMITED, DDS_LENGTH_UNLIMITED);
    else
      dds_qset_durability_service(q.get(), 0, DDS_HISTORY_KEEP_ALL, DDS_LENGTH_UNLIMITED, limits.max_samples,
                                  limits.max_instances, limits.max_samples_per_instance);
  }
  return q;
}

InstanceState instance_state(dds_instance_state_t s) {
  switch (s) {
    case DDS_IST_ALIVE: return InstanceState::alive;
    case DDS_IST_NOT_ALIVE_DISPOSED: return InstanceState::disposed;
    case DDS_IST_NOT_ALIVE_NO_WRITERS: break;
  }
  return InstanceState::no_writers;
}

std::chrono::system_clock::time_point to_time_point(dds_time_t t) {
  return std::chrono::system_clock::time_point(
      std::chrono::duration_cast<std::chrono::system_clock::duration>(std::chrono::nanoseconds(t)));
}

enum class Op { read, take };

// Reads or takes every sample into zeroed C samples of our own, converting each once. Not
// Cyclone's loans: 0.10 refills a cached loan for its largest size ever, overrunning a smaller
// pointer array on a later call.
template <class M, class Out>
void collect(dds_entity_t reader, Op how, Out&& out) {
  using C = typename Wire<M>::C;
  constexpr std::uint32_t mask = DDS_ANY_STATE;
  std::uint32_t max = 16;
  for (;;) {
    std::vector<C> samples(max);  // value-initialized: all zero
    // What Cyclone allocated into the samples it filled, whatever happens. Only those: freeing
    // every slot walks the type's descriptor for each, which an agent woken 200 times a second
    // on mostly empty readers paid for more than for anything else it did.
    struct Release {
      std::vector<C>& samples;
      std::size_t filled = 0;
      ~Release() {
        for (std::size_t i = 0; i < filled; ++i)
          dds_sample_free(&samples[i], &Wire<M>::descriptor(), DDS_FREE_CONTENTS);
      }
    } release{samples};
    std::vector<void*> buf(max);
    for (std::uint32_t i = 0; i < max; ++i) buf[i] = &samples[i];
    std::vector<dds_sample_info_t> info(max);
    const dds_return_t n = how == Op::take ? dds_take_mask(reader, buf.data(), info.data(), max, max, mask)
                                           : dds_read_mask(reader, buf.data(), info.data(), max, max, mask);
    if (n > 0) release.filled = static_cast<std::size_t>(n);
    const bool full = n >= 0 && static_cast<std::uint32_t>(n) == max;
    // A read that filled the buffer starts again with a bigger one: read leaves samples in
    // place, so only the last, complete attempt is delivered. A take just continues.
    if (n > 0 && (how == Op::take || !full))
      for (dds_return_t i = 0; i < n; ++i) out(samples[i], info[i]);
    check(n, how == Op::take ? "dds_take" : "dds_read");
    if (!full) return;
    if (how == Op::read) max *= 4;
  }
}

}  // namespace

// ---- Qos

Qos& Qos::reliable(std::chrono::milliseconds max_blocking) {
  reliability_ = Reliability::reliable;
  max_blocking_ = max_blocking;
  return *this;
}
Qos& Qos::best_effort() {
  reliability_ = Reliability::best_effort;
  return *this;
}
Qos& Qos::volatile_() {
  durability_ = Durability::volatile_;
  return *this;
}
Qos& Qos::transient_local() {
  durability_ = Durability::transient_local;
  return *this;
}
Qos& Qos::keep_last(std::int32_t depth) {
  if (depth < 1) throw std::invalid_argument("Qos::keep_last: depth must be at least 1");
  history_ = History::keep_last;
  depth_ = depth;
  return *this;
}
Qos& Qos::keep_all() {
  history_ = History::keep_all;
  return *this;
}
Qos& Qos::liveliness_automatic(std::chrono::milliseconds lease) {
  lease_ = lease;
  return *this;
}
Qos& Qos::deadline(std::chrono::milliseconds period) {
  deadline_ = period;
  return *this;
}
Qos& Qos::resource_limits(ResourceLimits limits) {
  limits_ = limits;
  return *this;
}
Qos& Qos::autodispose_unregistered(bool on) {
  autodispose_ = on;
  return *this;
}
Qos& Qos::partition(std::string name) {
  partition_ = std::move(name);
  return *this;
}

// ---- Entity

namespace detail {

Entity& Entity::operator=(Entity&& other) noexcept {
  if (this != &other) {
    if (handle_ > 0) dds_delete(handle_);
    handle_ = other.handle_;
    other.handle_ = 0;
  }
  return *this;
}

// Errors are ignored: the entity may already be gone with its participant.
Entity::~Entity() { destroy(); }

void Entity::destroy() noexcept {
  if (handle_ > 0) dds_delete(handle_);
  handle_ = 0;
}

}  // namespace detail

// ---- Participant

// No QoS and no config string: the domain is configured from CYCLONEDDS_URI.
namespace {

// Cyclone binds its multicast sockets to INADDR_ANY, and on Linux such a socket receives the
// datagrams of every group that any socket of the host has joined (IP_MULTICAST_ALL, on by
// default). So with the whole fleet on one machine every process received every bid, offer and
// notice of every network partition of multicast.xml, parsed it and dropped it: the partition
// groups spared nothing, and in bursts the receive buffers overflowed (tens of thousands of
// drops a second). Turned off on this process's IPv4 UDP sockets, each receives only the groups
// it joined itself, as Cyclone assumes. The sockets exist once the domain's first participant
// does; groups joined later are unaffected by the option. No other UDP socket of ours relies on
// groups joined elsewhere.
void receive_only_joined_groups() {
#ifdef IP_MULTICAST_ALL
  std::error_code error;
  for (const auto& entry : std::filesystem::directory_iterator("/proc/self/fd", error)) {
    const int fd = std::atoi(entry.path().filename().c_str());
    struct stat st {};
    if (fstat(fd, &st) != 0 || !S_ISSOCK(st.st_mode)) continue;
    int type = 0, domain = 0;
    socklen_t length = sizeof type;
    if (getsockopt(fd, SOL_SOCKET, SO_TYPE, &type, &length) != 0 || type != SOCK_DGRAM) continue;
    length = sizeof domain;
    if (getsockopt(fd, SOL_SOCKET, SO_DOMAIN, &domain, &length) != 0 || domain != AF_INET) continue;
    const int off = 0;
    setsockopt(fd, IPPROTO_IP, IP_MULTICAST_ALL, &off, sizeof off);
  }
#endif
}

}  // namespace

Participant::Participant(std::uint32_t domain_id)
    : detail::Entity(check(dds_create_participant(domain_id, nullptr, nullptr),
                           ("dds_create_participant(domain " + std::to_string(domain_id) + ")").c_str())),
      domain_id_(domain_id) {
  receive_only_joined_groups();
}

SecurityFiles SecurityFiles::of(const std::filesystem::path& dir, const std::string& name) {
  // A folder holding only this participant's files, flat, is one too (systemd's credentials
  // directory, where each file is passed by LoadCredential=: deploy/systemd).
  const std::filesystem::path own = std::filesystem::exists(dir / name) || !std::filesystem::exists(dir / "key.pem") ? dir / name : dir;
  SecurityFiles f{dir / "identity_ca.pem",   own / "cert.pem",    own / "key.pem",
                  dir / "permissions_ca.pem", dir / "governance.p7s", own / "permissions.p7s"};
  for (const auto* file : {&f.identity_ca, &f.certificate, &f.private_key, &f.permissions_ca, &f.governance, &f.permissions})
    if (!std::filesystem::exists(*file))
      throw Error("DDS Security credentials of " + name + ": no " + file->string() +
                      " (deploy/dds-security/make-fleet-credentials.sh makes them)",
                  DDS_RETCODE_BAD_PARAMETER);
  return f;
}

namespace {

// The participant QoS of DDS Security, built explicitly: Cyclone's three built-in plugins (by
// full path: Debian keeps them out of the loader's search path) and the participant's files.
dds_qos_t* security_qos(const SecurityFiles& f) {
  dds_qos_t* qos = dds_create_qos();
  const auto file = [](const std::filesystem::path& p) { return "file:" + std::filesystem::absolute(p).string(); };
  const std::string dir = HMR_DDS_SECURITY_PLUGIN_DIR;
  const std::pair<const char*, std::string> properties[] = {
      {"dds.sec.auth.library.path", dir + "/libdds_security_auth.so"},
      {"dds.sec.auth.library.init", "init_authentication"},
      {"dds.sec.auth.library.finalize", "finalize_authentication"},
      {"dds.sec.crypto.library.path", dir + "/libdds_security_crypto.so"},
      {"dds.sec.crypto.library.init", "init_crypto"},
      {"dds.sec.crypto.library.finalize", "finalize_crypto"},
      {"dds.sec.access.library.path", dir + "/libdds_security_ac.so"},
      {"dds.sec.access.library.init", "init_access_control"},
      {"dds.sec.access.library.finalize", "finalize_access_control"},
      {"dds.sec.auth.identity_ca", file(f.identity_ca)},
      {"dds.sec.auth.identity_certificate", file(f.certificate)},
      {"dds.sec.auth.private_key", file(f.private_key)},
      {"dds.sec.access.permissions_ca", file(f.permissions_ca)},
      {"dds.sec.access.governance", file(f.governance)},
      {"dds.sec.access.permissions", file(f.permissions)},
  };
  for (const auto& [name, value] : properties) dds_qset_prop(qos, name, value.c_str());
  return qos;
}

dds_entity_t create_secured(std::uint32_t domain_id, const SecurityFiles& security) {
  dds_qos_t* qos = security_qos(security);
  const dds_entity_t participant = dds_create_participant(domain_id, qos, nullptr);
  dds_delete_qos(qos);
  return check(participant, ("dds_create_participant(domain " + std::to_string(domain_id) + ", secured as " +
                             security.certificate.parent_path().filename().string() + ")")
                                .c_str());
}

}  // namespace

Participant::Participant(std::uint32_t domain_id, const SecurityFiles& security)
    : detail::Entity(create_secured(domain_id, security)), domain_id_(domain_id) {
  receive_only_joined_groups();
}

Participant join_domain(std::uint32_t domain, const std::filesystem::path& credentials, const std::string& name) {
  if (credentials.empty()) return Participant(domain);
  return Participant(domain, SecurityFiles::of(credentials, name));
}

// ---- Topic, Writer, Reader

template <class M>
Topic<M>::Topic(Participant& participant, std::string name)
    : detail::Entity(check(dds_create_topic(Access::handle(participant), &Wire<M>::descriptor(), name.c_str(), nullptr,
                                            nullptr),
                           "dds_create_topic")),
      name_(std::move(name)) {}

template <class M>
Writer<M>::Writer(Participant& participant, Topic<M>& topic, const Qos& qos)
    : detail::Entity(check(dds_create_writer(Access::handle(participant), Access::handle(topic),
                                             to_dds(qos, EntityKind::writer).get(), nullptr),
                           "dds_create_writer")) {}

template <class M>
void Writer<M>::write(const M& message) {
  check(dds_write(Access::handle(*this), CSample<M>(message).get()), "dds_write");
}

template <class M>
void Writer<M>::write_once(const M& message) {
  const CSample<M> sample(message);
  check(dds_write(Access::handle(*this), sample.get()), "dds_write");
  check(dds_unregister_instance(Access::handle(*this), sample.get()), "dds_unregister_instance");
}

template <class M>
void Writer<M>::dispose(const M& message) {
  check(dds_dispose(Access::handle(*this), CSample<M>(message).get()), "dds_dispose");
}

template <class M>
void Writer<M>::unregister(const M& message) {
  check(dds_unregister_instance(Access::handle(*this), CSample<M>(message).get()), "dds_unregister_instance");
}

template <class M>
std::size_t Writer<M>::matched_readers() const {
  dds_publication_matched_status_t status;
  check(dds_get_publication_matched_status(Access::handle(*this), &status), "dds_get_publication_matched_status");
  return status.current_count;
}

template <class M>
bool Writer<M>::wait_for_acks(std::chrono::milliseconds timeout) {
  const dds_return_t rc = dds_wait_for_acks(Access::handle(*this), to_duration(timeout));
  if (rc == DDS_RETCODE_TIMEOUT) return false;
  check(rc, "dds_wait_for_acks");
  return true;
}

std::size_t ReaderBase::matched_writers() const {
  dds_subscription_matched_status_t status;
  check(dds_get_subscription_matched_status(Access::handle(*this), &status), "dds_get_subscription_matched_status");
  return status.current_count;
}

// The condition a WaitSet waits on: samples not yet read or taken, of any instance state, so
// dispose and no-writers notifications wake it too; read() clears it as well as take(). Should
// it fail, the base Entity deletes the reader. A data listener is set by dds_create_reader itself,
// before the reader matches any writer (Cyclone copies the listener object).
ReaderBase::ReaderBase(std::int32_t participant, std::int32_t topic, const Qos& qos, DataAvailable on_data, void* arg)
    : detail::Entity(check(
          [&] {
            std::unique_ptr<dds_listener_t, decltype(&dds_delete_listener)> listener(
                on_data ? dds_create_listener(arg) : nullptr, &dds_delete_listener);
            if (listener) dds_lset_data_available(listener.get(), on_data);
            return dds_create_reader(participant, topic, to_dds(qos, EntityKind::reader).get(), listener.get());
          }(),
          "dds_create_reader")),
      unread_condition_(check(dds_create_readcondition(Access::handle(*this), DDS_NOT_READ_SAMPLE_STATE |
                                                                                   DDS_ANY_VIEW_STATE |
                                                                                   DDS_ANY_INSTANCE_STATE),
                              "dds_create_readcondition")) {}

namespace {

// Whom a sample is for: an offer's winner, a bid's or a reply's auctioneer.
const char* addressee_of(const hmr_msg_Offer& c) { return c.robot; }
template <class C>
const char* addressee_of(const C& c) { return c.auctioneer; }

template <class M>
bool addressed_to(const void* sample, void* addressee) {
  using C = typename Wire<M>::C;
  if constexpr (requires(const C& c) { c.auctioneer; }) {
    const char* to = addressee_of(*static_cast<const C*>(sample));
    return to != nullptr && *static_cast<const std::string*>(addressee) == to;
  } else {
    return true;
  }
}

// Sets the filter on the reader's own topic entity before the reader exists, as Cyclone requires.
template <class M>
std::int32_t filtered(Topic<M>& topic, std::string* addressee) {
  using C = typename Wire<M>::C;
  if constexpr (!requires(const C& c) { c.auctioneer; })
    throw std::logic_error("an addressed reader needs a message with an auctioneer field");
  check(dds_set_topic_filter_and_arg(Access::handle(topic), &addressed_to<M>, addressee), "dds_set_topic_filter_and_arg");
  return Access::handle(topic);
}

template <class M>
bool kept_by(const void* sample, void* keep) {
  try {  // nothing may unwind through Cyclone's C frames: a filter that throws keeps the sample
    const auto& c = *static_cast<const typename Wire<M>::C*>(sample);
    return (*static_cast<const std::function<bool(const M&)>*>(keep))(Wire<M>::from_c(c));
  } catch (...) {
    return true;
  }
}

template <class M>
std::int32_t filtered(Topic<M>& topic, std::function<bool(const M&)>* keep) {
  check(dds_set_topic_filter_and_arg(Access::handle(topic), &kept_by<M>, keep), "dds_set_topic_filter_and_arg");
  return Access::handle(topic);
}

template <class M>
std::vector<M> take_valid(dds_entity_t reader) {
  std::vector<M> out;
  collect<M>(reader, Op::take, [&](const auto& c, const dds_sample_info_t& info) {
    if (info.valid_data) out.push_back(Wire<M>::from_c(c));
  });
  return out;
}

// The data listener's entry point, on Cyclone's thread: takes through the handle Cyclone passes,
// so it depends on nothing but the listener itself. Nothing may unwind through Cyclone's frames.
template <class M>
void hand_to_listener(dds_entity_t reader, void* listener) {
  try {
    std::vector<M> taken = take_valid<M>(reader);
    if (!taken.empty()) (*static_cast<typename Reader<M>::Listener*>(listener))(std::move(taken));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "hmr::dds: a data listener threw: %s\n", e.what());
  } catch (...) {
    std::fprintf(stderr, "hmr::dds: a data listener threw\n");
  }
}

}  // namespace

template <class M>
Reader<M>::Reader(Participant& participant, Topic<M>& topic, const Qos& qos, Listener on_data)
    : Reader(participant, topic, qos, std::make_unique<Callbacks>(Callbacks{{}, {}, std::move(on_data)})) {}

template <class M>
Reader<M>::Reader(Participant& participant, Topic<M>& topic, const Qos& qos, std::function<bool(const M&)> keep,
                  Listener on_data)
    : Reader(participant, topic, qos,
             std::make_unique<Callbacks>(Callbacks{{}, std::move(keep), std::move(on_data)})) {}

template <class M>
Reader<M>::Reader(Participant& participant, Topic<M>& topic, const Qos& qos, std::string addressee, Listener on_data)
    : Reader(participant, topic, qos,
             std::make_unique<Callbacks>(Callbacks{std::move(addressee), {}, std::move(on_data)})) {}

// Should the reader fail, `callbacks` is still the parameter's and goes only after the base
// Entity has deleted the reader.
template <class M>
Reader<M>::Reader(Participant& participant, Topic<M>& topic, const Qos& qos, std::unique_ptr<Callbacks> callbacks)
    : ReaderBase(Access::handle(participant),
                 callbacks->addressee ? filtered(topic, &*callbacks->addressee)
                 : callbacks->keep    ? filtered(topic, &callbacks->keep)
                                      : Access::handle(topic),
                 qos, callbacks->on_data ? &hand_to_listener<M> : nullptr, &callbacks->on_data),
      callbacks_(std::move(callbacks)) {}

// The callbacks must outlive the reader: delete the reader first (Cyclone waits for a listener
// call in progress).
template <class M>
Reader<M>::~Reader() {
  destroy();
}

template <class M>
std::vector<M> Reader<M>::take() {
  return take_valid<M>(Access::handle(*this));
}

template <class M>
std::vector<Sample<M>> Reader<M>::take_samples() {
  std::vector<Sample<M>> out;
  collect<M>(Access::handle(*this), Op::take, [&](const auto& c, const dds_sample_info_t& info) {
    out.push_back({Wire<M>::from_c(c), info.valid_data, instance_state(info.instance_state),
                   to_time_point(info.source_timestamp)});
  });
  return out;
}

template <class M>
std::vector<M> Reader<M>::read() {
  std::vector<M> out;
  collect<M>(Access::handle(*this), Op::read, [&](const auto& c, const dds_sample_info_t& info) {
    if (info.valid_data) out.push_back(Wire<M>::from_c(c));
  });
  return out;
}

template <class M>
std::vector<Sample<M>> Reader<M>::read_samples() {
  std::vector<Sample<M>> out;
  collect<M>(Access::handle(*this), Op::read, [&](const auto& c, const dds_sample_info_t& info) {
    out.push_back({Wire<M>::from_c(c), info.valid_data, instance_state(info.instance_state),
                   to_time_point(info.source_timestamp)});
  });
  return out;
}

// ---- GuardCondition, WaitSet

GuardCondition::GuardCondition(Participant& participant)
    : detail::Entity(check(dds_create_guardcondition(Access::handle(participant)), "dds_create_guardcondition")) {}

void GuardCondition::trigger() { check(dds_set_guardcondition(Access::handle(*this), true), "dds_set_guardcondition"); }

void GuardCondition::reset() { check(dds_set_guardcondition(Access::handle(*this), false), "dds_set_guardcondition"); }

bool GuardCondition::triggered() const {
  bool on = false;
  check(dds_read_guardcondition(Access::handle(*this), &on), "dds_read_guardcondition");
  return on;
}

bool GuardCondition::take() {
  bool on = false;
  check(dds_take_guardcondition(Access::handle(*this), &on), "dds_take_guardcondition");
  return on;
}

WaitSet::WaitSet(Participant& participant)
    : detail::Entity(check(dds_create_waitset(Access::handle(participant)), "dds_create_waitset")) {}

WaitSet::Id WaitSet::attach(const ReaderBase& reader) {
  check(dds_waitset_attach(Access::handle(*this), Access::condition(reader), static_cast<dds_attach_t>(attached_)),
        "dds_waitset_attach");
  return attached_++;
}

WaitSet::Id WaitSet::attach(const GuardCondition& guard) {
  check(dds_waitset_attach(Access::handle(*this), Access::handle(guard), static_cast<dds_attach_t>(attached_)),
        "dds_waitset_attach");
  return attached_++;
}

std::vector<WaitSet::Id> WaitSet::wait(std::chrono::milliseconds timeout) {
  std::vector<dds_attach_t> xs(attached_);
  const dds_return_t n = check(dds_waitset_wait(Access::handle(*this), xs.data(), xs.size(), to_duration(timeout)),
                               "dds_waitset_wait");
  std::vector<Id> ready;
  for (std::size_t i = 0; i < std::min<std::size_t>(static_cast<std::size_t>(n), xs.size()); ++i)
    ready.push_back(static_cast<Id>(xs[i]));
  std::sort(ready.begin(), ready.end());
  return ready;
}

#define HMR_DDS_INSTANTIATE(M)    \
  template class Topic<msg::M>;   \
  template class Writer<msg::M>;  \
  template class Reader<msg::M>;
HMR_MESSAGE_TOPICS(HMR_DDS_INSTANTIATE)
#undef HMR_DDS_INSTANTIATE

}  // namespace hmr::dds
