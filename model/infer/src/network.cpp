// Network and Encoding: the weights and config, and the instruction-set variant of the
// Eigen forward pass (network_kernels.cpp) that this process runs (isa.h).
#include "mrta/infer/network.h"

#include <stdexcept>

#include "mrta/infer/isa.h"
#include "network_kernels.h"

namespace mrta::infer {

EncodingCore::~EncodingCore() = default;
NetworkCore::~NetworkCore() = default;

namespace {

/// The kernels of ActiveIsa(), among those this build compiled (MRTA_HAS_ISA_*).
const NetworkKernels& ActiveKernels() {
  static const NetworkKernels* const kernels = []() -> const NetworkKernels* {
    switch (ActiveIsa()) {
#if defined(MRTA_HAS_ISA_GENERIC)
      case Isa::kGeneric: return &isa_generic::Kernels();
#endif
#if defined(MRTA_HAS_ISA_AVX2)
      case Isa::kAvx2: return &isa_avx2::Kernels();
#endif
#if defined(MRTA_HAS_ISA_AVX512)
      case Isa::kAvx512: return &isa_avx512::Kernels();
#endif
#if defined(MRTA_HAS_ISA_NATIVE)
      case Isa::kNative: return &isa_native::Kernels();
#endif
      default: throw std::logic_error(std::string("no network kernels for the variant ") + IsaName(ActiveIsa()));
    }
  }();
  return *kernels;
}

/// An encoding's core, checked to come from the network's variant (`kernels`). The
/// process runs one variant, so they always agree; a core is cast to the variant's own type.
EncodingCore* Checked(const NetworkKernels* kernels, const NetworkKernels* encodingKernels, EncodingCore* core) {
  if (encodingKernels != kernels) throw std::logic_error("Network: an Encoding of another kernel variant");
  return core;
}

}  // namespace

struct Encoding::Impl {
  const NetworkKernels* kernels = nullptr;  // the variant that made `core`
  std::unique_ptr<EncodingCore> core;
};

Encoding::Encoding() : m_impl(std::make_unique<Impl>()) {
  m_impl->kernels = &ActiveKernels();
  m_impl->core = m_impl->kernels->newEncoding();
}
Encoding::~Encoding() = default;
Encoding::Encoding(Encoding&&) noexcept = default;
Encoding& Encoding::operator=(Encoding&&) noexcept = default;

const ActionSet& Encoding::Actions() const { return m_impl->core->Actions(); }
const float* Encoding::Rivals() const { return m_impl->core->Rivals(); }
const float* Encoding::LastChance() const { return m_impl->core->LastChance(); }
const float* Encoding::Cover() const { return m_impl->core->Cover(); }
std::vector<float> Encoding::NodeEmbeddings() const { return m_impl->core->NodeEmbeddings(); }

struct Network::Impl {
  WeightFile weights;
  ModelConfig cfg;
  const NetworkKernels* kernels = nullptr;
  std::unique_ptr<NetworkCore> core;
};

Network::Network(WeightFile weights) : m_impl(std::make_unique<Impl>()) {
  const std::string problem = weights.Validate();
  if (!problem.empty()) throw WeightError("weights: " + problem);
  Impl& m = *m_impl;
  m.weights = std::move(weights);
  m.cfg = m.weights.config;
  m.kernels = &ActiveKernels();
  m.core = m.kernels->newNetwork(m.weights);
}

Network::~Network() = default;

std::shared_ptr<const Network> Network::Load(const std::string& path) {
  return std::make_shared<const Network>(WeightFile::Read(path));
}

const ModelConfig& Network::config() const { return m_impl->cfg; }
const WeightFile& Network::weights() const { return m_impl->weights; }

void Network::Encode(const sim::Problem& p, Encoding* encoding) const {
  BeginEncode(p, encoding);
  while (!EncodeStep(encoding)) {
  }
}

void Network::BeginEncode(const sim::Problem& p, Encoding* encoding) const {
  Encoding::Impl& e = *encoding->m_impl;
  m_impl->core->BeginEncode(p, Checked(m_impl->kernels, e.kernels, e.core.get()));
}

bool Network::EncodeStep(Encoding* encoding) const {
  Encoding::Impl& e = *encoding->m_impl;
  return m_impl->core->EncodeStep(Checked(m_impl->kernels, e.kernels, e.core.get()));
}

void Network::EncodeFrom(const sim::Problem& p, const float* embeddings, Encoding* encoding) const {
  Encoding::Impl& e = *encoding->m_impl;
  m_impl->core->EncodeFrom(p, embeddings, Checked(m_impl->kernels, e.kernels, e.core.get()));
}

void Network::LogProbs(const sim::Mission& mission, Encoding* encoding, std::vector<float>* logProbs) const {
  Encoding::Impl& e = *encoding->m_impl;
  m_impl->core->LogProbs(mission, Checked(m_impl->kernels, e.kernels, e.core.get()), logProbs);
}

}  // namespace mrta::infer
