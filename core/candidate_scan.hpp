#pragma once
// Pass 1's scan of one particle's list candidates: which of them touch, with the touching ones'
// inputs copied into the pair batch (contact_batch.hpp) in candidate order.
//
// The scan has no branch on the data: each candidate's separation is written at the batch's next
// free entry, which advances only if the candidate touches. Whether one touches is close to a coin
// toss, so a branch on it would often be mispredicted. So would one on "touched at the last step"
// (about two thirds do): a contact that opened, touched then and not now, is rare; the loop only
// notes that one did, and its history is dropped after the loop.
#include <cstdint>

#include "contact_batch.hpp"
#include "material.hpp"

namespace pb {

// What the scan reads and the history it may reset. `image_shift` is Domain::image_shifts().
struct CandidateInputs {
  const Vec3* __restrict position;
  const Vec3* __restrict velocity;
  const Vec3* __restrict spin;
  const double* __restrict radius;
  const double* __restrict mass;
  const int* __restrict material;
  const std::uint32_t* __restrict partner;
  const std::uint8_t* __restrict image;
  const Vec3* __restrict image_shift;
  Vec3* __restrict spring;
  std::uint8_t* __restrict touching;
  const ContactTable* table;
};

inline constexpr std::uint32_t scan_chunk = 32;  // candidates per call; fits the batch after a flush
static_assert(scan_chunk <= PairBatch::capacity);

// The candidates in [start, stop) that touched at the last step and are not among the touching
// entries [first, last) of the batch lose their history.
[[gnu::noinline]] inline void drop_opened_contacts(const CandidateInputs& in, const PairBatch& b,
                                                   int first, int last, std::uint32_t start,
                                                   std::uint32_t stop) {
  int c = first;
  for (std::uint32_t p = start; p < stop; ++p) {
    if (c < last && b.pair[c] == p) {
      ++c;
    } else if (in.touching[p]) {
      in.touching[p] = 0;
      in.spring[p].setZero();
    }
  }
}

// Inputs of the touching entries [first, last) of the batch, all of particle i.
inline void fill_touching_entries(const CandidateInputs& in, std::uint32_t i, int first, int last,
                                  PairBatch& b) {
  for (int c = first; c < last; ++c) {
    const std::uint32_t p = b.pair[c], j = in.partner[p];
    const Vec3 dv = in.velocity[i] - in.velocity[j];
    b.particle[c] = i;
    b.params[c] = &in.table->pair(in.material[i], in.material[j]);
    b.radius_i[c] = in.radius[i];
    b.radius_j[c] = in.radius[j];
    b.mass_i[c] = in.mass[i];
    b.mass_j[c] = in.mass[j];
    b.vx[c] = dv.x();
    b.vy[c] = dv.y();
    b.vz[c] = dv.z();
    b.wix[c] = in.spin[i].x();
    b.wiy[c] = in.spin[i].y();
    b.wiz[c] = in.spin[i].z();
    b.wjx[c] = in.spin[j].x();
    b.wjy[c] = in.spin[j].y();
    b.wjz[c] = in.spin[j].z();
    b.sx[c] = in.spring[p].x();
    b.sy[c] = in.spring[p].y();
    b.sz[c] = in.spring[p].z();
  }
}

// Candidates [start, stop) of particle i (stop - start <= scan_chunk); the caller has made room:
// b.size + (stop - start) <= PairBatch::capacity.
inline void scan_candidates(const CandidateInputs& in, std::uint32_t i, std::uint32_t start,
                            std::uint32_t stop, PairBatch& b) {
  const Vec3 x_i = in.position[i];
  const double r_i = in.radius[i];
  int m = b.size;
  unsigned opened = 0;
  for (std::uint32_t p = start; p < stop; ++p) {
    const std::uint32_t j = in.partner[p];
    const Vec3 d = (x_i - in.position[j]) + in.image_shift[in.image[p]];  // the minimum image
    const double sum = r_i + in.radius[j];
    const bool touches = d.squaredNorm() < sum * sum;
    b.dx[m] = d.x();
    b.dy[m] = d.y();
    b.dz[m] = d.z();
    b.pair[m] = p;
    m += touches;
    opened |= in.touching[p] & static_cast<unsigned>(!touches);
  }
  if (opened) drop_opened_contacts(in, b, b.size, m, start, stop);
  fill_touching_entries(in, i, b.size, m, b);
  b.size = m;
}

}  // namespace pb
