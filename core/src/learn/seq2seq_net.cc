#include "evtraj/core/learn/seq2seq_net.h"

#include "evtraj/core/util/error.h"

namespace evtraj {

namespace {

template <typename T>
using RowMat = Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
template <typename T>
using MapM = Eigen::Map<RowMat<T>>;
template <typename T>
using CMapM = Eigen::Map<const RowMat<T>>;
template <typename T>
using MapV = Eigen::Map<Eigen::Matrix<T, Eigen::Dynamic, 1>>;
template <typename T>
using CMapV = Eigen::Map<const Eigen::Matrix<T, Eigen::Dynamic, 1>>;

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

}  // namespace

template <typename T>
Seq2SeqNet<T>::Seq2SeqNet(const Seq2SeqShape& shape, int max_batch)
    : shape_(shape), max_batch_(max_batch), layout_(ParamLayout(shape)) {
  shape_.Validate();
  EVTRAJ_CHECK(max_batch >= 1, "Seq2SeqNet: max_batch must be >= 1, got ", max_batch);
  const size_t b = max_batch;
  const size_t n = shape.hidden_size, g = 4 * n;
  const size_t in = shape.input_size, out = shape.output_size;
  const size_t ti = shape.w_in, to = shape.w_out;
  x_.resize(in * ti * b);
  target_.resize(out * to * b);
  y_.resize(out * to * b);
  dy_.resize(out * to * b);
  u_.resize(out * to * b);
  ge_.resize(g * ti * b);
  he_.resize(n * (ti + 1) * b);
  ce_.resize(n * (ti + 1) * b);
  tce_.resize(n * ti * b);
  gd_.resize(g * to * b);
  hd_.resize(n * (to + 1) * b);
  cd_.resize(n * (to + 1) * b);
  tcd_.resize(n * to * b);
  dhh_.resize(n * to * b);
  bias_e_.resize(g);
  bias_d_.resize(g);
  pre_.resize(g * b);
  dh_.resize(n * b);
  dc_.resize(n * b);
  tmp_.resize(n * b);
}

template <typename T>
void Seq2SeqNet<T>::LoadBatch(const double* inputs, const double* targets,
                              std::span<const size_t> index) {
  EVTRAJ_CHECK(!index.empty() && index.size() <= static_cast<size_t>(max_batch_),
               "Seq2SeqNet::LoadBatch: batch of ", index.size(), " windows, expected 1..",
               max_batch_);
  batch_ = static_cast<int>(index.size());
  const size_t b = batch_, in = shape_.input_size, out = shape_.output_size;
  const size_t ti = shape_.w_in, to = shape_.w_out;
  for (size_t k = 0; k < b; ++k) {
    const double* src = inputs + index[k] * ti * in;
    for (size_t t = 0; t < ti; ++t)
      for (size_t c = 0; c < in; ++c) x_[c * ti * b + t * b + k] = static_cast<T>(src[t * in + c]);
    if (targets == nullptr) continue;
    const double* tgt = targets + index[k] * to * out;
    for (size_t t = 0; t < to; ++t)
      for (size_t c = 0; c < out; ++c)
        target_[c * to * b + t * b + k] = static_cast<T>(tgt[t * out + c]);
  }
}

template <typename T>
void Seq2SeqNet<T>::Forward(const T* p) {
  const int n = shape_.hidden_size, g = 4 * n, in = shape_.input_size, out = shape_.output_size;
  const int d = shape_.decoder_input_size(), ti = shape_.w_in, to = shape_.w_out, b = batch_;
  const auto& L = layout_;
  CMapM<T> w_ih_e(p + L[0].offset, g, in), w_hh_e(p + L[1].offset, g, n);
  CMapM<T> w_ih_d(p + L[4].offset, g, d), w_hh_d(p + L[5].offset, g, n);
  CMapM<T> w_head(p + L[8].offset, out, n);
  CMapV<T> b_head(p + L[9].offset, out);
  MapV<T> bias_e(bias_e_.data(), g), bias_d(bias_d_.data(), g);
  bias_e = CMapV<T>(p + L[2].offset, g) + CMapV<T>(p + L[3].offset, g);
  bias_d = CMapV<T>(p + L[6].offset, g) + CMapV<T>(p + L[7].offset, g);

  // encoder: input projection of all steps at once, then the recurrence.
  MapM<T> x(x_.data(), in, ti * b), ge(ge_.data(), g, ti * b);
  MapM<T> he(he_.data(), n, (ti + 1) * b), ce(ce_.data(), n, (ti + 1) * b);
  MapM<T> tce(tce_.data(), n, ti * b);
  ge.noalias() = w_ih_e * x;
  ge.colwise() += bias_e;
  he.leftCols(b).setZero();
  ce.leftCols(b).setZero();
  for (int t = 0; t < ti; ++t) {
    CellForward(w_hh_e, ge.middleCols(t * b, b), he.middleCols(t * b, b), ce.middleCols(t * b, b),
                he.middleCols((t + 1) * b, b), ce.middleCols((t + 1) * b, b),
                tce.middleCols(t * b, b), n);
  }

  // decoder from the encoder's final state.
  MapM<T> gd(gd_.data(), g, to * b), hd(hd_.data(), n, (to + 1) * b);
  MapM<T> cd(cd_.data(), n, (to + 1) * b), tcd(tcd_.data(), n, to * b);
  MapM<T> y(y_.data(), out, to * b);
  hd.leftCols(b) = he.rightCols(b);
  cd.leftCols(b) = ce.rightCols(b);
  const auto step = [&](int t) {
    CellForward(w_hh_d, gd.middleCols(t * b, b), hd.middleCols(t * b, b), cd.middleCols(t * b, b),
                hd.middleCols((t + 1) * b, b), cd.middleCols((t + 1) * b, b),
                tcd.middleCols(t * b, b), n);
  };
  if (shape_.decoder == DecoderInput::kAutoregressive) {
    MapM<T> u(u_.data(), out, to * b);
    u.leftCols(b) = x.rightCols(b);
    for (int t = 0; t < to; ++t) {
      gd.middleCols(t * b, b).noalias() = w_ih_d * u.middleCols(t * b, b);
      gd.middleCols(t * b, b).colwise() += bias_d;
      step(t);
      auto yt = y.middleCols(t * b, b);
      yt.noalias() = w_head * hd.middleCols((t + 1) * b, b);
      yt.colwise() += b_head;
      if (t + 1 < to) u.middleCols((t + 1) * b, b) = yt;
    }
    return;
  }
  if (shape_.decoder == DecoderInput::kRepeat) {
    // the input is the same at every step: project it once.
    MapM<T> pre(pre_.data(), g, b);
    pre.noalias() = w_ih_d * hd.leftCols(b);
    pre.colwise() += bias_d;
    for (int t = 0; t < to; ++t) gd.middleCols(t * b, b) = pre;
  } else {
    gd.colwise() = bias_d;
  }
  for (int t = 0; t < to; ++t) step(t);
  y.noalias() = w_head * hd.rightCols(to * b);
  y.colwise() += b_head;
}

template <typename T>
double Seq2SeqNet<T>::SquaredError() const {
  const Eigen::Index size = static_cast<Eigen::Index>(shape_.output_size) * shape_.w_out * batch_;
  using V = Eigen::Map<const Eigen::Matrix<T, Eigen::Dynamic, 1>>;
  return static_cast<double>((V(y_.data(), size) - V(target_.data(), size)).squaredNorm());
}

template <typename T>
void Seq2SeqNet<T>::Backward(const T* p, T scale, T* grad) {
  const int n = shape_.hidden_size, g = 4 * n, in = shape_.input_size, out = shape_.output_size;
  const int d = shape_.decoder_input_size(), ti = shape_.w_in, to = shape_.w_out, b = batch_;
  const auto& L = layout_;
  CMapM<T> w_hh_e(p + L[1].offset, g, n);
  CMapM<T> w_ih_d(p + L[4].offset, g, d), w_hh_d(p + L[5].offset, g, n);
  CMapM<T> w_head(p + L[8].offset, out, n);
  MapM<T> dw_ih_e(grad + L[0].offset, g, in), dw_hh_e(grad + L[1].offset, g, n);
  MapV<T> db_ih_e(grad + L[2].offset, g), db_hh_e(grad + L[3].offset, g);
  MapM<T> dw_ih_d(grad + L[4].offset, g, d), dw_hh_d(grad + L[5].offset, g, n);
  MapV<T> db_ih_d(grad + L[6].offset, g), db_hh_d(grad + L[7].offset, g);
  MapM<T> dw_head(grad + L[8].offset, out, n);
  MapV<T> db_head(grad + L[9].offset, out);

  MapM<T> x(x_.data(), in, ti * b), ge(ge_.data(), g, ti * b);
  MapM<T> he(he_.data(), n, (ti + 1) * b), ce(ce_.data(), n, (ti + 1) * b);
  MapM<T> tce(tce_.data(), n, ti * b);
  MapM<T> gd(gd_.data(), g, to * b), hd(hd_.data(), n, (to + 1) * b);
  MapM<T> cd(cd_.data(), n, (to + 1) * b), tcd(tcd_.data(), n, to * b);
  MapM<T> y(y_.data(), out, to * b), target(target_.data(), out, to * b);
  MapM<T> dy(dy_.data(), out, to * b), dhh(dhh_.data(), n, to * b);
  MapM<T> dh(dh_.data(), n, b), dc(dc_.data(), n, b), tmp(tmp_.data(), n, b);

  // d(scale * sum of squares)/dy, and its path through the head into every decoder h.
  dy = (T(2) * scale) * (y - target);
  const bool ar = shape_.decoder == DecoderInput::kAutoregressive;
  if (!ar) dhh.noalias() = w_head.transpose() * dy;
  dh.setZero();
  dc.setZero();
  for (int t = to - 1; t >= 0; --t) {
    if (ar) {
      // y_t is also the input of step t+1.
      if (t + 1 < to) {
        dy.middleCols(t * b, b).noalias() += w_ih_d.transpose() * gd.middleCols((t + 1) * b, b);
      }
      dh.noalias() += w_head.transpose() * dy.middleCols(t * b, b);
    } else {
      dh += dhh.middleCols(t * b, b);
    }
    CellBackward(gd.middleCols(t * b, b), cd.middleCols(t * b, b), tcd.middleCols(t * b, b), dh, dc,
                 tmp, n);
    dh.noalias() = w_hh_d.transpose() * gd.middleCols(t * b, b);
  }
  dw_head.noalias() = dy * hd.rightCols(to * b).transpose();
  db_head = dy.rowwise().sum();
  dw_hh_d.noalias() = gd * hd.leftCols(to * b).transpose();
  db_ih_d = gd.rowwise().sum();
  db_hh_d = db_ih_d;
  switch (shape_.decoder) {
    case DecoderInput::kRepeat: {
      // every step saw the encoder's final h: sum the step gradients first.
      MapM<T> s(pre_.data(), g, b);
      s = gd.leftCols(b);
      for (int t = 1; t < to; ++t) s += gd.middleCols(t * b, b);
      dw_ih_d.noalias() = s * hd.leftCols(b).transpose();
      dh.noalias() += w_ih_d.transpose() * s;
      break;
    }
    case DecoderInput::kAutoregressive:
      dw_ih_d.noalias() = gd * MapM<T>(u_.data(), out, to * b).transpose();
      break;
    case DecoderInput::kZeros:
      dw_ih_d.setZero();
      break;
  }

  // encoder: only its final state reaches the loss.
  for (int t = ti - 1; t >= 0; --t) {
    CellBackward(ge.middleCols(t * b, b), ce.middleCols(t * b, b), tce.middleCols(t * b, b), dh, dc,
                 tmp, n);
    if (t > 0) dh.noalias() = w_hh_e.transpose() * ge.middleCols(t * b, b);
  }
  dw_hh_e.noalias() = ge * he.leftCols(ti * b).transpose();
  dw_ih_e.noalias() = ge * x.transpose();
  db_ih_e = ge.rowwise().sum();
  db_hh_e = db_ih_e;
}

template <typename T>
void Seq2SeqNet<T>::CopyOutputs(double* out) const {
  const size_t b = batch_, o = shape_.output_size, to = shape_.w_out;
  for (size_t k = 0; k < b; ++k)
    for (size_t t = 0; t < to; ++t)
      for (size_t c = 0; c < o; ++c) out[(k * to + t) * o + c] = y_[c * to * b + t * b + k];
}

template <typename T>
T Seq2SeqNet<T>::encoder_final_h(int b, int j) const {
  return he_[static_cast<size_t>(j) * (shape_.w_in + 1) * batch_ + shape_.w_in * batch_ + b];
}

template <typename T>
T Seq2SeqNet<T>::encoder_final_c(int b, int j) const {
  return ce_[static_cast<size_t>(j) * (shape_.w_in + 1) * batch_ + shape_.w_in * batch_ + b];
}

template class Seq2SeqNet<float>;
template class Seq2SeqNet<double>;

}  // namespace evtraj
