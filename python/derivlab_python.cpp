// The `derivlab` Python module: the estimator's designs, batch estimates of recorded signals
// and the streaming estimator, on numpy arrays. Errors of the C++ library reach Python as
// ValueError with the library's message; long computations run without the GIL.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <mutex>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "derivlab/analysis/csv.h"
#include "derivlab/analysis/estimate_signal.h"
#include "derivlab/estimator/design.h"
#include "derivlab/estimator/streaming.h"
#include "derivlab/estimator/uniform_filter.h"
#include "derivlab/text/number.h"
#include "derivlab/version.h"

namespace py = pybind11;
namespace est = derivlab::estimator;
namespace analysis = derivlab::analysis;

namespace {

using At = std::variant<std::string, double>;
using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;

// Runs `f`, turning every library error (bad design, too few usable samples, ...) into
// ValueError with the library's message.
template <class F>
auto ValueErrors(F&& f) -> decltype(f()) {
  try {
    return f();
  } catch (const py::error_already_set&) {
    throw;
  } catch (const std::bad_alloc&) {
    throw;
  } catch (const std::exception& e) {
    throw py::value_error(e.what());
  }
}

// `at` as the library's evaluation point in a window of `window_s` seconds: "end", "center" or
// seconds after the oldest sample.
est::EvalPoint ParseAt(const At& at, double window_s) {
  if (const auto* text = std::get_if<std::string>(&at)) return est::EvalPoint::Parse(*text, window_s);
  const est::EvalPoint point = est::EvalPoint::At(std::get<double>(at));
  point.CheckIn(window_s);
  return point;
}

// The length of `a`; ValueError naming it unless it is one-dimensional.
std::size_t OneDimensional(const Array& a, const char* name) {
  if (a.ndim() != 1) {
    throw py::value_error(std::string(name) + " must be one-dimensional, not " +
                          std::to_string(a.ndim()) + "-dimensional");
  }
  return static_cast<std::size_t>(a.shape(0));
}

py::array_t<double> ToArray(const std::vector<double>& v) {
  return py::array_t<double>(static_cast<py::ssize_t>(v.size()), v.data());
}

// The status texts by code: an EstimateStatus value (0..2), then kStatusRefused + a Refusal.
constexpr std::uint8_t kStatusRefused = 3;
constexpr std::size_t kStatusCodes = kStatusRefused + 5;

const char* StatusName(std::uint8_t code) {
  if (code < kStatusRefused) return est::ToString(static_cast<est::EstimateStatus>(code));
  return analysis::CsvStatus(static_cast<est::Refusal>(code - kStatusRefused));
}

// The status code of a pushed sample (the text of derivlab estimate's CSV).
std::uint8_t StatusCode(est::Refusal r, const est::Estimate& e) {
  return r == est::Refusal::kNone ? static_cast<std::uint8_t>(e.status)
                                  : static_cast<std::uint8_t>(kStatusRefused + static_cast<int>(r));
}

// The statuses as a numpy array of fixed-width strings (dtype "<U<longest present>"), written
// straight into its buffer, one precomputed UCS-4 row per code (a Python str per sample, then
// numpy.array of the list, cost more than the estimate itself). Fills without the GIL. The
// array is a view of a uint32 array (status.base), so it does not own its data.
template <class Code>
py::array Strings(const std::vector<Code>& codes) {
  std::array<bool, kStatusCodes> present{};
  for (const Code c : codes) present[static_cast<std::uint8_t>(c)] = true;
  std::size_t width = 1;
  for (std::size_t c = 0; c < kStatusCodes; ++c) {
    if (present[c]) width = std::max(width, std::strlen(StatusName(static_cast<std::uint8_t>(c))));
  }
  // Allocated as UCS-4 code points (numpy stores "U" so), then viewed as strings: numpy
  // zero-fills a new "U" array with calloc, which on Linux costs a 4 KiB page fault per 114
  // samples, while a numeric array of that size gets transparent huge pages.
  py::array_t<std::uint32_t> buffer(static_cast<py::ssize_t>(codes.size() * width));
  auto* chars = buffer.mutable_data();
  py::array out = buffer.attr("view")(py::dtype("<U" + std::to_string(width)));
  std::vector<std::uint32_t> rows(kStatusCodes * width, 0u);     // zero-padded, as numpy pads
  for (std::size_t c = 0; c < kStatusCodes; ++c) {
    const char* name = StatusName(static_cast<std::uint8_t>(c));
    for (std::size_t k = 0; k < width && name[k] != '\0'; ++k) {
      rows[c * width + k] = static_cast<unsigned char>(name[k]);
    }
  }
  {
    py::gil_scoped_release release;
    // Runs of one status (the "ready" rows of a whole record) are filled by doubling copies:
    // a few large memcpy calls instead of one per row.
    const std::size_t bytes = width * sizeof(std::uint32_t);
    for (std::size_t i = 0; i < codes.size();) {
      std::size_t end = i + 1;
      while (end < codes.size() && codes[end] == codes[i]) ++end;
      std::uint32_t* run = chars + i * width;
      std::memcpy(run, rows.data() + static_cast<std::uint8_t>(codes[i]) * width, bytes);
      for (std::size_t filled = 1; filled < end - i;) {
        const std::size_t more = std::min(filled, end - i - filled);
        std::memcpy(run + filled * width, run, more * bytes);
        filled += more;
      }
      i = end;
    }
  }
  return out;
}

// The status code of a RowEstimate's text (the general path of estimate).
std::uint8_t CodeOf(const char* status) {
  for (std::size_t c = 0; c < kStatusCodes; ++c) {
    if (std::strcmp(status, StatusName(static_cast<std::uint8_t>(c))) == 0) {
      return static_cast<std::uint8_t>(c);
    }
  }
  throw std::logic_error(std::string("unknown status ") + status);
}

est::Design MakeDesign(int n, double ts_s, int deriv, std::optional<int> order, const At& at) {
  return ValueErrors([&] {
    est::DesignSpec spec{.deriv = deriv, .order = order.value_or(deriv), .n = n, .ts_s = ts_s};
    spec.Validate();
    spec.at = ParseAt(at, spec.window_s());
    return est::Design(spec);
  });
}

// True when every sample is finite and newer than the one before, so that no row is refused
// (the rule of analysis::SortSignalRows, estimator::CheckSample against the newest used row)
// and the used rows are the input itself.
bool AllUsable(const double* t, const double* y, std::size_t count) {
  if (count < 2) return false;
  for (std::size_t k = 0; k < count; ++k) {
    const std::optional<double> newest = k == 0 ? std::nullopt : std::optional(t[k - 1]);
    if (est::CheckSample(t[k], y[k], newest) != est::Refusal::kNone) return false;
  }
  return true;
}

py::tuple Estimate(const Array& t_in, const Array& y_in, int deriv, std::optional<int> order,
                   double window_s, std::optional<At> at, const std::string& mode,
                   std::optional<double> ts_s) {
  // Read in place (no copy): forcecast made them contiguous doubles already.
  const std::size_t count = OneDimensional(t_in, "t"), y_count = OneDimensional(y_in, "y");
  if (count != y_count) {
    throw py::value_error("t and y differ in length: " + std::to_string(count) + " and " +
                          std::to_string(y_count));
  }
  est::BatchMode batch_mode = est::BatchMode::kCausal;
  if (mode == "offline") {
    batch_mode = est::BatchMode::kOffline;
    if (at) throw py::value_error("at cannot be used with mode=\"offline\" (offline estimates "
                                  "refer to their own sample)");
  } else if (mode != "causal") {
    throw py::value_error("mode \"" + mode + "\" is not \"causal\" or \"offline\"");
  }
  if (!(window_s > 0.0) || !std::isfinite(window_s)) {
    throw py::value_error("window " + derivlab::text::Num(window_s) + " s is not positive and finite");
  }
  // One entry per input row, written straight into the numpy arrays: every extra copy of a
  // million samples costs page faults.
  py::array_t<double> value(static_cast<py::ssize_t>(count));
  py::array_t<double> t_eval(static_cast<py::ssize_t>(count));
  std::vector<std::uint8_t> status;             // the general path's status codes
  std::vector<est::EstimateStatus> fast_status;  // the fast path's (no row is refused)
  {
    const double* t = t_in.data();
    const double* y = y_in.data();
    double* out_value = value.mutable_data();
    double* out_t = t_eval.mutable_data();
    py::gil_scoped_release release;
    ValueErrors([&] {
      // The design on the used times (the median spacing when ts is not given).
      auto configure = [&](std::span<const double> used_t_s) {
        est::StreamConfig config;
        config.order = order.value_or(deriv);
        est::ValidateDerivOrder(deriv, config.order);
        if (ts_s) {
          config.ts_s = *ts_s;
          config.n = est::DesignSpec::SamplesForWindow(window_s, *ts_s);
        } else {
          config.ts_s = analysis::MedianSpacing({used_t_s.begin(), used_t_s.end()});
          const std::optional<int> n = analysis::SamplesOnSpacing(window_s, config.ts_s);
          if (!n) {
            throw std::invalid_argument(
                "window " + derivlab::text::Num(window_s) + " s is not a whole number of the "
                "median sample spacing " + derivlab::text::Num(config.ts_s) + " s; pass ts");
          }
          config.n = *n;
        }
        config.at = ParseAt(at.value_or(At{"end"}), config.n * config.ts_s);
        config.Validate();
        return config;
      };
      // Fast path, the same computation as the general one below when no row is refused
      // (estimator::EstimateBatch, causal, then analysis::RowEstimates) without its copies.
      // With ts given the design does not depend on the times, so the rows are checked by the
      // stream itself: the general path starts over when it refused one.
      if (batch_mode == est::BatchMode::kCausal && count >= 2 && (ts_s || AllUsable(t, y, count))) {
        est::StreamingEstimator stream(configure({t, count}));
        fast_status.resize(count);
        stream.PushMany({t, count}, {y, count},
                        {.d = out_value, .stride = 1, .first = deriv, .last = deriv,
                         .t_eval = out_t, .status = fast_status.data()});
        if (stream.counters().accepted == count) return;
        fast_status.clear();
      }
      analysis::CsvColumns columns;
      columns.source = "estimate";
      columns.names = {"t", "y"};
      columns.values = {std::vector<double>(t, t + count), std::vector<double>(y, y + count)};
      columns.lines.resize(count);
      for (std::size_t r = 0; r < count; ++r) columns.lines[r] = r + 1;
      analysis::SignalRows signal = analysis::SortSignalRows(columns, "t", "y");
      const est::StreamConfig config = configure(signal.used_t_s);
      const std::vector<analysis::RowEstimate> rows =
          analysis::RowEstimates(analysis::EstimateSignal(
              std::move(signal), {.config = config, .deriv = deriv, .mode = batch_mode}));
      status.resize(count);
      for (std::size_t r = 0; r < count; ++r) {
        out_value[r] = rows[r].value;
        out_t[r] = rows[r].t_eval_s;
        status[r] = CodeOf(rows[r].status);
      }
    });
  }
  return py::make_tuple(value, t_eval, fast_status.empty() ? Strings(status) : Strings(fast_status));
}

// The design's FIR over a uniformly sampled signal (estimator::UniformFilter), without the GIL.
py::array_t<double> FilterUniform(const est::Design& d, const Array& y_in,
                                  std::optional<std::string> method) {
  const std::size_t count = OneDimensional(y_in, "y");
  std::optional<est::FirMethod> m;
  if (method) {
    if (*method == "direct") {
      m = est::FirMethod::kDirect;
    } else if (*method == "moments") {
      m = est::FirMethod::kMoments;
    } else {
      throw py::value_error("method \"" + *method + "\" is not \"direct\" or \"moments\"");
    }
  }
  const est::UniformFilter filter(d, m);
  py::array_t<double> out(static_cast<py::ssize_t>(count));
  const double* y = y_in.data();
  double* o = out.mutable_data();
  {
    py::gil_scoped_release release;
    filter.Apply({y, count}, {o, count});
  }
  return out;
}

// The streaming estimator with its last estimate, as Python sees it.
class Streaming {
 public:
  Streaming(int n, double ts_s, int order, const At& at, int history_samples,
            double uniform_tolerance)
      : estimator_(ValueErrors([&] {
          est::StreamConfig c;
          c.order = order;
          c.n = n;
          c.ts_s = ts_s;
          c.history_samples = history_samples;
          c.uniform_tolerance = uniform_tolerance;
          est::DesignSpec{.deriv = 0, .order = order, .n = n, .ts_s = ts_s}.Validate();
          c.at = ParseAt(at, c.n * c.ts_s);
          return est::StreamingEstimator(c);
        })) {}

  py::tuple Push(double t_s, double y) {
    const std::unique_lock lock = Lock();
    est::Refusal refusal = est::Refusal::kNone;
    const est::Estimate& e = estimator_.Update(t_s, y, &refusal);
    const int m = estimator_.config().order;
    std::vector<double> d(m + 1, NAN);
    double t_eval = NAN;
    if (refusal == est::Refusal::kNone && e.ready()) {
      for (int k = 0; k <= m; ++k) d[k] = e.d[k];
      t_eval = e.t_s;
    }
    return py::make_tuple(ToArray(d), t_eval, StatusName(StatusCode(refusal, e)));
  }

  py::tuple PushMany(const Array& t_in, const Array& y_in) {
    // Read in place (no copy): forcecast made them contiguous doubles already.
    const std::size_t count = OneDimensional(t_in, "t"), y_count = OneDimensional(y_in, "y");
    if (count != y_count) {
      throw py::value_error("t and y differ in length: " + std::to_string(count) + " and " +
                            std::to_string(y_count));
    }
    const int m = estimator_.config().order;
    py::array_t<double> d({static_cast<py::ssize_t>(count), static_cast<py::ssize_t>(m + 1)});
    py::array_t<double> t_eval(static_cast<py::ssize_t>(count));
    std::vector<std::uint8_t> status(count);
    {
      const double* t = t_in.data();
      const double* y = y_in.data();
      double* out = d.mutable_data();
      double* out_t = t_eval.mutable_data();
      py::gil_scoped_release release;
      // Taken without the GIL, and given back before the GIL is taken again (end of scope).
      const std::lock_guard lock(mutex_);
      std::vector<est::Refusal> refusals(count);
      std::vector<est::EstimateStatus> statuses(count);
      estimator_.PushMany({t, count}, {y, count},
                          {.d = out, .stride = static_cast<std::size_t>(m + 1), .first = 0,
                           .last = m, .t_eval = out_t, .refusal = refusals.data(),
                           .status = statuses.data()});
      for (std::size_t i = 0; i < count; ++i) {
        status[i] = refusals[i] == est::Refusal::kNone
                        ? static_cast<std::uint8_t>(statuses[i])
                        : static_cast<std::uint8_t>(kStatusRefused + static_cast<int>(refusals[i]));
      }
    }
    return py::make_tuple(d, t_eval, Strings(status));
  }

  // The configuration is fixed at construction: read without the lock.
  const est::StreamConfig& config() const { return estimator_.config(); }
  est::StreamCounters counters() const {
    const std::unique_lock lock = Lock();
    return estimator_.counters();
  }
  void Reset() {
    const std::unique_lock lock = Lock();
    estimator_.Reset();
  }

 private:
  // push_many runs without the GIL, so two Python threads may use one Streaming at once: every
  // call that reads or changes the estimator holds mutex_. Called with the GIL held: when
  // another thread's push_many has the lock, waits for it without the GIL, which that thread
  // needs to return.
  std::unique_lock<std::mutex> Lock() const {
    std::unique_lock lock(mutex_, std::try_to_lock);
    if (!lock.owns_lock()) {
      py::gil_scoped_release release;
      lock.lock();
    }
    return lock;
  }

  est::StreamingEstimator estimator_;
  mutable std::mutex mutex_;
};

}  // namespace

PYBIND11_MODULE(derivlab, m) {
  m.doc() =
      "Least-squares polynomial derivative estimation (Mai & Hillermeier): FIR designs with "
      "their noise gain, Cramer-Rao bound, delay and bias; batch estimates of recorded signals "
      "on their actual (possibly non-uniform) timestamps; a streaming estimator.\n\n"
      "Errors in the arguments raise ValueError with the message of the C++ library.";
  m.attr("__version__") = derivlab::kVersion;
  m.attr("MAX_ORDER") = est::kMaxOrder;

  py::class_<est::Design>(m, "Design",
      "A least-squares derivative estimator: a polynomial of order M fitted to the n+1 samples "
      "of a window T = n*ts (eq. (2)-(4)), its j-th derivative evaluated at one point of the "
      "window (eq. (5)-(6)), as FIR weights h with estimate = h . y (eq. (12)).")
      .def(py::init(&MakeDesign), py::kw_only(), py::arg("n"), py::arg("ts"), py::arg("deriv") = 1,
           py::arg("order") = py::none(), py::arg("at") = "end",
           "n: window length in sampling intervals (n+1 samples); ts: sampling time in seconds; "
           "deriv: the derivative j; order: the polynomial order M >= j (default M = j); at: "
           "\"end\" (newest sample), \"center\" or seconds after the oldest sample. "
           "Raises ValueError naming the refused field.")
      .def_property_readonly("weights",
          [](const est::Design& d) { return ToArray(d.weights()); },
          "FIR weights h, oldest sample first (n+1 of them), per second^deriv: the j-th "
          "derivative of the least-squares polynomial, eq. (5) and (12). Equal to "
          "scipy.signal.savgol_coeffs(n+1, order, deriv, delta=ts, pos=..., use=\"dot\").")
      .def_property_readonly("noise_gain", &est::Design::NoiseGainExact,
          "Exact variance gain Var(estimate)/sigma^2 = sum(h^2) = c^T (V^T V)^-1 c, eq. (7), (14).")
      .def_property_readonly("noise_gain_approx", &est::Design::NoiseGainApprox,
          "Approximate variance gain from the inverse of the Hilbert matrix, eq. (26)-(28).")
      .def_property_readonly("crb_gain", &est::Design::CrbGain,
          "Cramer-Rao bound of the j-th derivative per sigma^2 under white Gaussian noise, "
          "eq. (16)-(17), from the Fisher information.")
      .def_property_readonly("delay_s", &est::Design::DelayS,
          "Predicted delay in seconds for a signal of degree j+1 (Section III, Theorem 1): T/2 "
          "for M = j at the newest sample, 0 for M >= j+1.")
      .def_property_readonly("bias_per_unit", &est::Design::BiasPerUnit,
          "Leading bias per unit of the signal's (M+1)-th derivative: estimate - truth = "
          "bias_per_unit * x^(M+1) for a signal of degree M+1 (Section III).")
      .def("predicted_std", &est::Design::PredictedStd, py::arg("sigma"),
           "Predicted standard deviation of the estimate for white sensor noise of standard "
           "deviation sigma: sigma * sqrt(noise_gain), eq. (7).")
      .def("filter", &FilterUniform, py::arg("y"), py::kw_only(), py::arg("method") = py::none(),
           "filter(y, *, method=None) -> array: the estimate of every window of n+1 samples of a "
           "uniformly sampled y (spacing ts), out[k] = weights . y[k-n:k+1], NaN for k < n: "
           "numpy.convolve(y, weights[::-1], \"valid\") in out[n:]. method \"direct\" (the FIR, "
           "bit for bit the weights' dot product), \"moments\" (running moments, O(M) per "
           "sample, to rounding) or None (the faster for this design).")
      .def_property_readonly("n", [](const est::Design& d) { return d.spec().n; })
      .def_property_readonly("ts", [](const est::Design& d) { return d.spec().ts_s; })
      .def_property_readonly("deriv", [](const est::Design& d) { return d.spec().deriv; })
      .def_property_readonly("order", [](const est::Design& d) { return d.spec().order; })
      .def_property_readonly("window_s", [](const est::Design& d) { return d.spec().window_s(); })
      .def_property_readonly("at", [](const est::Design& d) { return d.spec().at.ToString(); })
      .def("__repr__", [](const est::Design& d) {
        const est::DesignSpec& s = d.spec();
        return "derivlab.Design(n=" + std::to_string(s.n) + ", ts=" + derivlab::text::Num(s.ts_s) +
               ", deriv=" + std::to_string(s.deriv) + ", order=" + std::to_string(s.order) +
               ", at=" + s.at.ToString() + ")";
      });

  m.def("estimate", &Estimate, py::arg("t"), py::arg("y"), py::kw_only(), py::arg("deriv") = 1,
        py::arg("order") = py::none(), py::arg("window"), py::arg("at") = py::none(),
        py::arg("mode") = "causal", py::arg("ts") = py::none(),
        "estimate(t, y, *, deriv=1, order=None, window, at=None, mode=\"causal\", ts=None) -> "
        "(estimates, t_eval, status)\n\n"
        "The j-th derivative of a recorded signal y(t) (eq. (1)) on its actual, possibly "
        "non-uniform timestamps, as `derivlab estimate` computes it: a least-squares fit of "
        "order M (default M = j) on each window of `window` seconds (eq. (12)). ts: the nominal "
        "sampling time (default: the median spacing of t). mode \"causal\": the window ends at "
        "each sample, evaluated at `at` (\"end\", \"center\" or seconds after the window's "
        "oldest sample; delayed by delay_s); \"offline\": the window is centred on each sample "
        "(Section IV, no delay for M = j). Returns one entry per input sample: the estimate and "
        "the instant it refers to (NaN where none) and a status (\"ready\", \"degraded\", "
        "\"not-ready\" or \"rejected-not-finite\", \"rejected-duplicate-time\", "
        "\"rejected-out-of-order\"). Raises ValueError for a bad design or input.");

  py::class_<Streaming>(m, "Streaming",
      "The online estimator: push (t, y) samples one at a time and read the derivatives 0..M of "
      "the least-squares polynomial (eq. (2)-(5)) of the newest window at its evaluation point. "
      "Non-uniform or gapped windows are fitted exactly on their timestamps; refused samples "
      "(not finite, duplicate or older time) are counted and leave the state unchanged.")
      .def(py::init<int, double, int, const At&, int, double>(), py::kw_only(), py::arg("n"),
           py::arg("ts"), py::arg("order") = 1, py::arg("at") = "end",
           py::arg("history_samples") = 0, py::arg("uniform_tolerance") = 1e-6,
           "n: window length in sampling intervals; ts: nominal sampling time in seconds; order: "
           "M; at: \"end\", \"center\" or seconds after the oldest sample. Raises ValueError.")
      .def("push", &Streaming::Push, py::arg("t"), py::arg("y"),
           "push(t, y) -> (d, t_eval, status): d[k] is the k-th derivative at t_eval for "
           "k = 0..M (NaN while not ready or when the sample is refused).")
      .def("push_many", &Streaming::PushMany, py::arg("t"), py::arg("y"),
           "push_many(t, y) -> (d, t_eval, status) for arrays: d has shape (len(t), M+1), "
           "row i as push(t[i], y[i]) returns it. Runs without the GIL; calls on one Streaming "
           "from several threads take turns (each call whole).")
      .def("reset", &Streaming::Reset, "Forgets the history (counters are kept).")
      .def_property_readonly("order", [](const Streaming& s) { return s.config().order; })
      .def_property_readonly("n", [](const Streaming& s) { return s.config().n; })
      .def_property_readonly("ts", [](const Streaming& s) { return s.config().ts_s; })
      .def_property_readonly("counters", [](const Streaming& s) {
        const est::StreamCounters c = s.counters();
        py::dict d;
        d["accepted"] = c.accepted;
        d["rejected_non_finite"] = c.rejected_non_finite;
        d["rejected_duplicate"] = c.rejected_duplicate;
        d["rejected_out_of_order"] = c.rejected_out_of_order;
        d["gaps"] = c.gaps;
        d["degraded_estimates"] = c.degraded_estimates;
        return d;
      }, "What the stream saw, by outcome (nothing is dropped silently).");
}
