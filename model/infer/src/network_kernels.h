// Between the networks' public classes (network.cpp, compiled once) and their Eigen
// implementation (network_kernels.cpp, compiled once per instruction-set variant into
// namespace isa_<variant>: model/CMakeLists.txt, docs/model.md "Instruction sets").
// No Eigen type crosses this interface: each variant's Eigen is its own code, compiled
// with its own alignment (EIGEN_MAX_ALIGN_BYTES 16, 32 or 64), and made private to the
// variant's object at build time, so a matrix allocated by one variant must never be
// used or freed by another.
#pragma once

#include <memory>
#include <vector>

#include "mrta/infer/network.h"

namespace mrta::infer {

/// One mission's precomputation and decision scratch, owned by an Encoding. Made and used
/// by one variant only.
class EncodingCore {
 public:
  virtual ~EncodingCore();
  virtual std::vector<float> NodeEmbeddings() const = 0;
  virtual const ActionSet& Actions() const = 0;
  virtual const float* Rivals() const = 0;
  virtual const float* LastChance() const = 0;
  virtual const float* Cover() const = 0;
};

/// A network's matrices and its forward pass, owned by a Network; immutable once built and
/// shared by threads. `encoding` must come from the same variant's NewEncoding().
class NetworkCore {
 public:
  virtual ~NetworkCore();
  /// Network::BeginEncode and EncodeStep (Encode is the two in a loop).
  virtual void BeginEncode(const sim::Problem& problem, EncodingCore* encoding) const = 0;
  virtual bool EncodeStep(EncodingCore* encoding) const = 0;
  virtual void EncodeFrom(const sim::Problem& problem, const float* embeddings, EncodingCore* encoding) const = 0;
  virtual void LogProbs(const sim::Mission& mission, EncodingCore* encoding, std::vector<float>* logProbs) const = 0;
};

/// One variant's entry points.
struct NetworkKernels {
  /// From validated weights (WeightFile::Validate), which the core does not keep.
  std::unique_ptr<NetworkCore> (*newNetwork)(const WeightFile& weights);
  std::unique_ptr<EncodingCore> (*newEncoding)();
};

// Each compiled variant defines its Kernels(); the only symbols its object exports.
namespace isa_generic { const NetworkKernels& Kernels(); }
namespace isa_avx2 { const NetworkKernels& Kernels(); }
namespace isa_avx512 { const NetworkKernels& Kernels(); }
namespace isa_native { const NetworkKernels& Kernels(); }

}  // namespace mrta::infer
