#pragma once
/// @file
/// Typed topics, writers and readers over idlc-generated C types.
///
/// A C type T becomes usable once TopicTraits<T> names its descriptor and default topic name
/// (see DERIVLAB_DDS_TOPIC and derivlab/msg/topics.h). Writer<T> and Reader<T> own their
/// topic and their status listener; all handles are deleted in the right order.

#include <dds/dds.h>

#include <cstdint>
#include <exception>
#include <functional>
#include <memory>
#include <string>
#include <utility>

#include "derivlab/dds/entity.h"
#include "derivlab/dds/qos.h"
#include "derivlab/dds/status.h"

namespace derivlab::dds {

/// Specialise for each generated type: `descriptor()` and `kName` (default topic name).
template <class T>
struct TopicTraits;

/// Declares TopicTraits for the generated C type `CType` with default topic name `NAME`.
#define DERIVLAB_DDS_TOPIC(CType, NAME)                                      \
  template <>                                                               \
  struct derivlab::dds::TopicTraits<CType> {                                \
    static const dds_topic_descriptor_t* descriptor() { return &CType##_desc; } \
    static constexpr const char* kName = NAME;                              \
  }

/// A topic of type T. Several Topic objects of the same name may exist in one participant.
template <class T>
class Topic {
 public:
  /// Throws DdsError (e.g. a name already used with another type).
  Topic(const Participant& p, const std::string& name = TopicTraits<T>::kName)
      : name_(name),
        entity_(dds_create_topic(p.get(), TopicTraits<T>::descriptor(), name.c_str(), nullptr,
                                 nullptr),
                "dds_create_topic") {}
  dds_entity_t get() const noexcept { return entity_.get(); }
  const std::string& name() const noexcept { return name_; }

 private:
  std::string name_;
  Entity entity_;
};

namespace detail {
inline std::unique_ptr<StatusState> NewState(const std::string& topic, StatusCallback cb) {
  auto s = std::make_unique<StatusState>();
  s->topic = topic;
  s->callback = std::move(cb);
  return s;
}
struct ListenerDeleter {
  void operator()(dds_listener_t* l) const noexcept { dds_delete_listener(l); }
};
using ListenerPtr = std::unique_ptr<dds_listener_t, ListenerDeleter>;
}  // namespace detail

/// A typed data writer owning its topic. Move-only.
template <class T>
class Writer {
 public:
  /// Creates topic + writer with `qos` (use a preset from qos.h). `on_event` (optional) is
  /// called on a DDS thread for status events. Throws DdsError.
  Writer(const Participant& p, const Qos& qos, const std::string& topic = TopicTraits<T>::kName,
         StatusCallback on_event = {})
      : state_(detail::NewState(topic, std::move(on_event))), topic_(p, topic) {
    detail::ListenerPtr l(MakeStatusListener(state_.get()));
    writer_ = Entity(dds_create_writer(p.get(), topic_.get(), qos.get(), l.get()),
                     "dds_create_writer");
  }
  Writer(Writer&&) noexcept = default;
  Writer& operator=(Writer&&) noexcept = default;

  /// Publishes `sample` (source timestamp now). Returns false when flow control kept it
  /// blocked past the QoS max_blocking_time (DDS_RETCODE_TIMEOUT); throws DdsError otherwise.
  /// In a process whose participant has kBurstWriterConfig, a writer not set to batch sends
  /// at once (it flushes after each write); a batching writer waits for Flush().
  bool Write(const T& sample) {
    const dds_return_t rc = dds_write(writer_.get(), &sample);
    if (!batch_) dds_write_flush(writer_.get());
    if (rc == DDS_RETCODE_TIMEOUT) return false;
    Check(rc, "dds_write");
    return true;
  }
  /// Batching: Write() queues, Flush() sends the queue in as few packets as possible. Only has
  /// an effect when the participant was created with kBurstWriterConfig.
  void SetBatching(bool on) noexcept { batch_ = on; }
  /// Sends what batched writes queued; a no-op without batching. Call after a burst of Write()s.
  void Flush() noexcept { dds_write_flush(writer_.get()); }
  /// Disposes the instance whose key fields are those of `key` (readers see NOT_ALIVE_DISPOSED).
  void Dispose(const T& key) {
    Check(dds_dispose(writer_.get(), &key), "dds_dispose");
    if (!batch_) dds_write_flush(writer_.get());
  }
  /// Unregisters the instance of `key` (readers see NOT_ALIVE_NO_WRITERS when none is left).
  void Unregister(const T& key) {
    Check(dds_unregister_instance(writer_.get(), &key), "dds_unregister_instance");
    if (!batch_) dds_write_flush(writer_.get());
  }
  /// Waits up to `timeout_s` for at least `count` matched readers; true when they matched.
  /// Blocks on the publication-matched status (StatusState::WaitMatched), no polling.
  bool WaitForReaders(std::uint32_t count, double timeout_s) const;
  /// Waits up to `timeout_s` until a reader whose USER_DATA is `tag` (e.g. kRecorderTag)
  /// matched this writer; true when it did. Woken by matches, no polling.
  bool WaitForTaggedReader(const std::string& tag, double timeout_s) const {
    return state_->WaitMatchedUntil([&] { return MatchesReaderTagged(writer_.get(), tag); },
                                    timeout_s);
  }
  /// Waits up to `timeout_s` until every matched reliable reader acknowledged all samples.
  bool WaitForAcks(double timeout_s) const {
    return dds_wait_for_acks(writer_.get(), ToDuration(timeout_s)) == DDS_RETCODE_OK;
  }
  /// Readers matched now.
  std::uint32_t matched() const {
    dds_publication_matched_status_t st{};
    Check(dds_get_publication_matched_status(writer_.get(), &st), "publication_matched");
    return st.current_count;
  }
  const StatusCounters& counters() const noexcept { return state_->counters; }
  dds_entity_t get() const noexcept { return writer_.get(); }
  const std::string& topic_name() const noexcept { return topic_.name(); }

 private:
  // Destruction order (reverse): writer_, topic_, then the listener state it points to.
  std::unique_ptr<StatusState> state_;
  Topic<T> topic_;
  Entity writer_;
  bool batch_ = false;
};

/// Metadata of one taken sample.
struct SampleInfo {
  bool valid_data = false;  ///< false: an instance-state notification; only key fields are set
  dds_instance_state_t instance_state = DDS_IST_ALIVE;
  dds_time_t source_timestamp_ns = 0;
  dds_instance_handle_t publication_handle = 0;
  /// True when the instance was disposed or lost all its writers.
  bool instance_gone() const { return instance_state != DDS_IST_ALIVE; }
};

/// A typed data reader owning its topic, with a read condition for waitsets. Move-only.
template <class T>
class Reader {
 public:
  /// Creates topic + reader with `qos` (a preset from qos.h). Throws DdsError.
  Reader(const Participant& p, const Qos& qos, const std::string& topic = TopicTraits<T>::kName,
         StatusCallback on_event = {})
      : state_(detail::NewState(topic, std::move(on_event))), topic_(p, topic) {
    detail::ListenerPtr l(MakeStatusListener(state_.get()));
    reader_ = Entity(dds_create_reader(p.get(), topic_.get(), qos.get(), l.get()),
                     "dds_create_reader");
    condition_ = Entity(dds_create_readcondition(reader_.get(), DDS_ANY_STATE),
                        "dds_create_readcondition");
  }
  Reader(Reader&&) noexcept = default;
  Reader& operator=(Reader&&) noexcept = default;

  /// Takes every available sample (in batches of up to 64) and calls
  /// `fn(const T& sample, const SampleInfo& info)` for each; returns how many were taken.
  /// Samples are loaned from DDS for the duration of the call only.
  template <class F>
  int Take(F&& fn) {
    constexpr int kBatch = 64;
    int total = 0;
    for (;;) {
      void* samples[kBatch] = {};
      dds_sample_info_t infos[kBatch];
      const dds_return_t n = dds_take(reader_.get(), samples, infos, kBatch, kBatch);
      Check(n, "dds_take");
      if (n == 0) break;
      // Return the loan even when fn throws.
      struct Loan {
        dds_entity_t r;
        void** s;
        dds_return_t n;
        ~Loan() { dds_return_loan(r, s, n); }
      } loan{reader_.get(), samples, n};
      for (int i = 0; i < n; ++i) {
        SampleInfo info;
        info.valid_data = infos[i].valid_data;
        info.instance_state = infos[i].instance_state;
        info.source_timestamp_ns = infos[i].source_timestamp;
        info.publication_handle = infos[i].publication_handle;
        fn(*static_cast<const T*>(samples[i]), info);
      }
      total += n;
      if (n < kBatch) break;
    }
    return total;
  }
  /// Calls `fn()` on Cyclone's receive thread as soon as data arrived, instead of waking a
  /// waitset thread: one thread hand-off less between the writer and the handler (the
  /// low-latency path of real-time nodes). `fn` typically calls Take(); it runs concurrently
  /// with the owner's other threads (guard shared state) and must not block: a reliable write
  /// that blocks in flow control there would stall the acknowledgements it waits for.
  /// `fn` is also called once here, for what arrived before. An exception from `fn` is caught
  /// (it must not unwind through Cyclone's C code): the first one is kept for
  /// RethrowListenerError() and `on_error` (e.g. Service::RequestStop) is called.
  /// An empty `fn` removes the listener; either call waits until a callback in progress has
  /// returned, so after SetDataListener({}) nothing of the old `fn` runs any more. Do not
  /// attach condition() to a waitset as well: the listener takes the samples first.
  /// Not to be called from inside `fn`. Throws DdsError.
  void SetDataListener(std::function<void()> fn, std::function<void()> on_error = {}) {
    Install(false);  // waits for a callback in progress: nothing reads on_data after this
    state_->on_data = nullptr;
    if (!fn) return;
    state_->on_data = [s = state_.get(), fn = std::move(fn), on_error = std::move(on_error)] {
      try {
        fn();
      } catch (...) {
        if (!s->listener_error) s->listener_error = std::current_exception();
        if (on_error) on_error();
      }
    };
    Install(true);
    state_->on_data();  // what arrived before the listener was in place
  }
  /// Rethrows (once) what a data listener threw. Call after SetDataListener({}).
  void RethrowListenerError() {
    if (auto e = std::exchange(state_->listener_error, nullptr)) std::rethrow_exception(e);
  }
  /// Removes `reader`'s data listener when it goes out of scope, also when an exception leaves
  /// the owner's loop: the listener's handler uses state the owner destroys after it.
  class ListenerScope {
   public:
    explicit ListenerScope(Reader& reader) noexcept : reader_(&reader) {}
    ListenerScope(const ListenerScope&) = delete;
    ListenerScope& operator=(const ListenerScope&) = delete;
    ~ListenerScope() {
      try {
        reader_->SetDataListener({});
      } catch (...) {  // the reader's own destructor removes it at the latest
      }
    }

   private:
    Reader* reader_;
  };
  /// Waits up to `timeout_s` for at least `count` matched writers; true when they matched.
  /// Blocks on the subscription-matched status (StatusState::WaitMatched), no polling.
  bool WaitForWriters(std::uint32_t count, double timeout_s) const;
  /// Writers matched now.
  std::uint32_t matched() const {
    dds_subscription_matched_status_t st{};
    Check(dds_get_subscription_matched_status(reader_.get(), &st), "subscription_matched");
    return st.current_count;
  }
  const StatusCounters& counters() const noexcept { return state_->counters; }
  /// Triggers while samples are available: attach it to a WaitSet.
  dds_entity_t condition() const noexcept { return condition_.get(); }
  dds_entity_t get() const noexcept { return reader_.get(); }
  const std::string& topic_name() const noexcept { return topic_.name(); }

 private:
  // Replaces the reader's listener: the status callbacks, plus data-available when `data`.
  void Install(bool data) {
    detail::ListenerPtr l(MakeStatusListener(state_.get(), data));
    Check(dds_set_listener(reader_.get(), l.get()), "dds_set_listener");
  }

  std::unique_ptr<StatusState> state_;
  Topic<T> topic_;
  Entity reader_;
  Entity condition_;
};

template <class T>
bool Writer<T>::WaitForReaders(std::uint32_t count, double timeout_s) const {
  return state_->WaitMatched(count, timeout_s);
}
template <class T>
bool Reader<T>::WaitForWriters(std::uint32_t count, double timeout_s) const {
  return state_->WaitMatched(count, timeout_s);
}

}  // namespace derivlab::dds
