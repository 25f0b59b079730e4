// One LSTM cell step forward and back on Eigen blocks (PyTorch gate order i, f, g, o) for the
// end-point net: a copy of seq2seq_net.cc's (left untouched in its anonymous namespace so this
// branch does not change the seq2seq build); folding the two into this header is a follow-up.
// Internal to core_learn.
#pragma once

#include <Eigen/Core>
#include <type_traits>

namespace evtraj::detail {

// One LSTM step: g holds W_ih x + b on entry, the activated gates i, f, g, o on exit.
template <class W, class G, class HP, class CP, class HN, class CN, class TC>
void CellForward(const W& w_hh, G&& g, const HP& h_prev, const CP& c_prev, HN&& h, CN&& c, TC&& tc,
                 int n) {
  g.noalias() += w_hh * h_prev;
  g.topRows(2 * n) = g.topRows(2 * n).array().logistic();
  g.middleRows(2 * n, n) = g.middleRows(2 * n, n).array().tanh();
  g.bottomRows(n) = g.bottomRows(n).array().logistic();
  c = g.middleRows(n, n).cwiseProduct(c_prev) + g.topRows(n).cwiseProduct(g.middleRows(2 * n, n));
  tc = c.array().tanh();
  h = g.bottomRows(n).cwiseProduct(tc);
}

// Back through one LSTM step. On entry g holds the activated gates, dh = dL/dh_t (all paths),
// dc = dL/dc_t from the future; on exit g holds dL/dz_t and dc = dL/dc_{t-1}.
template <class G, class CP, class TC, class DH, class DC, class TMP>
void CellBackward(G&& g, const CP& c_prev, const TC& tc, const DH& dh, DC&& dc, TMP&& tmp, int n) {
  using T = typename std::decay_t<G>::Scalar;
  auto i = g.topRows(n).array();
  auto f = g.middleRows(n, n).array();
  auto gg = g.middleRows(2 * n, n).array();
  auto o = g.bottomRows(n).array();
  auto dca = dc.array();
  auto tmpa = tmp.array();
  const auto tca = tc.array();
  const auto dha = dh.array();
  dca += dha * o * (T(1) - tca.square());
  o = dha * tca * o * (T(1) - o);
  tmpa = dca * i;
  i = dca * gg * i * (T(1) - i);
  gg = tmpa * (T(1) - gg.square());
  tmpa = dca * f;
  f = dca * c_prev.array() * f * (T(1) - f);
  dca = tmpa;
}

}  // namespace evtraj::detail
