// Private to common/dds/src: ties each hmr::msg type to the C type and topic descriptor idlc
// generated from idl/hmr_fleet.idl. The conversions are in wire.cpp.
#pragma once

#include <dds/dds.h>

#include "hmr/msg/messages.hpp"
#include "hmr_fleet.h"

namespace hmr::dds::detail {

// Wire<M>::to_c fills a zeroed C sample with memory from dds_alloc (strings and sequence buffers
// copied), which CSample releases with dds_sample_free; from_c copies everything out. Both walk
// the message's member list (hmr/msg/fields.hpp), in wire.cpp, for every type of HMR_MESSAGE_TOPICS.
template <class M>
struct Wire;

#define HMR_DDS_WIRE(M)                                                                       \
  template <>                                                                                 \
  struct Wire<msg::M> {                                                                       \
    using C = hmr_msg_##M;                                                                    \
    static const dds_topic_descriptor_t& descriptor() noexcept { return hmr_msg_##M##_desc; } \
    static void to_c(const msg::M& in, C& out);                                               \
    static msg::M from_c(const C& in);                                                        \
  };
HMR_MESSAGE_TOPICS(HMR_DDS_WIRE)
#undef HMR_DDS_WIRE

// A C sample converted from a message, owning its copies for one write/dispose/unregister.
template <class M>
class CSample {
 public:
  explicit CSample(const M& message) {
    try {
      Wire<M>::to_c(message, c_);
    } catch (...) {  // what was filled in before the failure
      dds_sample_free(&c_, &Wire<M>::descriptor(), DDS_FREE_CONTENTS);
      throw;
    }
  }
  ~CSample() { dds_sample_free(&c_, &Wire<M>::descriptor(), DDS_FREE_CONTENTS); }
  CSample(const CSample&) = delete;
  CSample& operator=(const CSample&) = delete;
  const void* get() const noexcept { return &c_; }

 private:
  typename Wire<M>::C c_{};
};

}  // namespace hmr::dds::detail
