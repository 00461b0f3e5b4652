// LSAO (lsao.h): frame set-up, directions and lines, and the scalar kernels (sweep, gather,
// filter). Every stage writes disjoint outputs per task (a line, a row), so the result does not
// depend on scheduling.
#include "screenspace/lsao.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

#include "core/bsdf.h"
#include "core/trace.h"
#include "screenspace/lsao_kernels.h"
#include "screenspace/lsao_scalar.h"

namespace gloam {
using lsao::Vec3f;

std::string LsaoSettings::Validate() const {
  if (directions < 2 || directions > 180 || directions % 2) return "directions must be even, 2..180";
  if (interleave && directions % 18) return "directions must be a multiple of 18 with the 3x3 interleave";
  if (stepPixels < 1 || stepPixels > 64) return "step must be 1..64 pixels";
  if (lineSpacing < 1 || lineSpacing > 16) return "line spacing must be 1..16 pixels";
  if (!(nearFieldPixels >= 0 && nearFieldPixels <= 16)) return "near-field distance must be 0..16 pixels";
  if (!(radius > 0 && radius <= 1e6)) return "radius must be in (0, 1e6] m";
  if (!(tangentBias >= 0 && tangentBias <= 1)) return "tangent bias must be in [0, 1]";
  if (stackSize != 4 && stackSize != 8 && stackSize != 16 && stackSize != 32 && stackSize != 64)
    return "stack size must be 4, 8, 16, 32 or 64";
  if (diffuse && (!interleave || directions != 36)) return "the screen-space diffuse needs the 3x3 interleave of 36 directions";
  return "";
}

float Lsao::LineJitter(int direction, int line, uint32_t frameIndex) {
  uint64_t h = ((uint64_t(uint32_t(direction)) << 32) | uint32_t(line)) * 0x9E3779B97F4A7C15ull + frameIndex;
  h ^= h >> 30;
  h *= 0xBF58476D1CE4E5B9ull;
  h ^= h >> 27;
  h *= 0x94D049BB133111EBull;
  h ^= h >> 31;
  return float(h >> 40) * (1.0f / 16777216.0f);
}

int Lsao::GatheredSlices(int x, int y, int slices, bool interleave, int* out) {
  if (!interleave) {
    for (int k = 0; k < slices; ++k) out[k] = k;
    return slices;
  }
  const int pattern = (x % 3) + 3 * (y % 3);
  int n = 0;
  for (int k = pattern; k < slices; k += 9) out[n++] = k;
  return n;
}

namespace {
using Clock = std::chrono::steady_clock;
double Ms(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double, std::milli>(b - a).count(); }


// The view-space direction of a screen step (dx, dy) pixels at fixed depth (exact for
// perspective and orthographic projections, whose inverse's w row does not depend on x and y).
Vec3f ScreenStepInView(const dmat4& viewFromClip, int width, int height, double dx, double dy) {
  const double ndx = 2.0 * dx / width, ndy = -2.0 * dy / height;
  const glm::dvec4 v = viewFromClip[0] * ndx + viewFromClip[1] * ndy;
  return {float(v.x), float(v.y), float(v.z)};
}

// The view-space point at screen point (fx, fy) (pixel centres at integers) with the bilinear
// depth of its 4 pixels (see lsao.h); false off screen or without geometry there. `depth` has
// 0 where there is no geometry. The scalar twin of PointAt in lsao_kernels.cc.
bool PointAt(const float* depth, int stride, int w, int h, const float* m, float fx, float fy, Vec3f* out) {
  if (!(fx >= 0.0f && fy >= 0.0f && fx <= float(w - 1) && fy <= float(h - 1))) return false;
  const int x0 = int(fx), y0 = int(fy);
  const int x1 = std::min(x0 + 1, w - 1), y1 = std::min(y0 + 1, h - 1);
  const float tx = fx - float(x0), ty = fy - float(y0);
  const float d00 = depth[size_t(y0) * stride + x0], d10 = depth[size_t(y0) * stride + x1];
  const float d01 = depth[size_t(y1) * stride + x0], d11 = depth[size_t(y1) * stride + x1];
  float d;
  if (d00 > 0.0f && d10 > 0.0f && d01 > 0.0f && d11 > 0.0f) {
    const float top = d00 + tx * (d10 - d00), bottom = d01 + tx * (d11 - d01);
    d = top + ty * (bottom - top);
  } else {
    const bool right = tx >= 0.5f, down = ty >= 0.5f;
    d = right ? (down ? d11 : d10) : (down ? d01 : d00);
    if (!(d > 0.0f)) return false;
  }
  if (!(d <= 1.0f)) return false;
  const float ndcX = (fx + 0.5f) * (2.0f / float(w)) - 1.0f, ndcY = (fy + 0.5f) * (-2.0f / float(h)) + 1.0f;
  float v[4];
  for (int r = 0; r < 4; ++r) v[r] = ((m[r] * ndcX + m[4 + r] * ndcY) + m[8 + r] * d) + m[12 + r];
  const float inv = 1.0f / v[3];
  *out = {v[0] * inv, v[1] * inv, std::min(v[2] * inv, -1e-30f)};
  return true;
}

// The set-up's view-space point at pixel (x, y); false off screen or without geometry there
// (the set-up writes z = 1 there). The scalar twin of PixelAt in lsao_kernels.cc.
bool PixelAt(const lsao::GatherContext& c, int x, int y, Vec3f* out) {
  if (x < 0 || y < 0 || x >= c.width || y >= c.height) return false;
  const float z = c.posZ[size_t(y) * size_t(c.stride) + size_t(x)];
  *out = lsao::PixelPoint(c.rayX, c.rayY, lsao::PixelNdcX(x, c.width), lsao::PixelNdcY(y, c.height), z);
  return z < 0.0f;
}

// `slices` evenly spaced slices of screen angle pi (k + 1/2) / slices, both sides (direction 2k
// along +, 2k + 1 along -): unit screen directions and the view-space steps towards their
// occluders (the horizon baseline's and the brute-force references').
struct EvenSlices {
  std::vector<Vec3f> towards;
  std::vector<float> dirX, dirY;
  float span = 0;
  Vec3f txy{0, 0, 0};  // the cross product of the view-space steps of one pixel along x and y
};
EvenSlices MakeEvenSlices(const dmat4& viewFromClip, int w, int h, int slices) {
  EvenSlices es;
  es.towards.resize(size_t(2 * slices));
  es.dirX.resize(size_t(2 * slices));
  es.dirY.resize(size_t(2 * slices));
  es.span = float(3.14159265358979323846 / slices);
  es.txy = lsao::Cross(ScreenStepInView(viewFromClip, w, h, 1, 0), ScreenStepInView(viewFromClip, w, h, 0, 1));
  for (int k = 0; k < slices; ++k) {
    const double theta = 3.14159265358979323846 * (k + 0.5) / slices;
    for (int side = 0; side < 2; ++side) {
      const double dx = side ? -std::cos(theta) : std::cos(theta), dy = side ? -std::sin(theta) : std::sin(theta);
      es.dirX[size_t(2 * k + side)] = float(dx);
      es.dirY[size_t(2 * k + side)] = float(dy);
      es.towards[size_t(2 * k + side)] = ScreenStepInView(viewFromClip, w, h, -dx, -dy);
    }
  }
  return es;
}

Vec3f ViewDirection(const lsao::FrameSetup& fs, Vec3f p) {
  if (!fs.perspective) return fs.orthoView;
  const float l2 = lsao::Dot(p, p);
  return lsao::Scale(p, -1.0f / std::sqrt(l2));
}
}  // namespace

void RenderHorizonAo(const GBuffer& gb, const FrameContext& frame, const LsaoSettings& settings, int slices, int steps,
                     Plane<float>* ao, bool reference) {
  // The positions, normals and frame of an LSAO run (its set-up stage), then a plain march.
  const LsaoSettings& s = settings;
  Lsao setup;
  setup.Setup(gb, frame, s, reference);
  const int w = frame.width, h = frame.height;
  if (ao->width() != w || ao->height() != h) ao->Allocate(w, h);
  const dmat4 viewFromClip = glm::inverse(frame.clipFromView);
  const lsao::FrameSetup fs = setup.frameSetup_;
  const EvenSlices es = MakeEvenSlices(viewFromClip, w, h, slices);
  const Vec3f txy = es.txy;
  const float span = es.span;
  const std::vector<Vec3f>& towards = es.towards;
  const std::vector<float>&dirX = es.dirX, &dirY = es.dirY;
  // Pixels per metre at unit distance (perspective) or per metre (orthographic): the march
  // covers 4 radii, or (steps = 0) every pixel to the screen edge or 8 radii (f < 1/65).
  const double pxPerMetre = 0.5 * h * std::abs(frame.clipFromView[1][1]);
  lsao::GatherContext gc;
  gc.width = w;
  gc.height = h;
  gc.stride = setup.posX_.rowStride();
  gc.falloffLerp = s.falloffLerp;
  gc.perspective = fs.perspective;
  gc.invRadius2 = fs.invRadius2;
  gc.orthoView = fs.orthoView;
  gc.txy = txy;
  gc.viewFromClip = setup.viewFromClip_;
  std::copy(setup.rayX_, setup.rayX_ + 4, gc.rayX);
  std::copy(setup.rayY_, setup.rayY_ + 4, gc.rayY);
  gc.posX = setup.posX_.data(), gc.posY = setup.posY_.data(), gc.posZ = setup.posZ_.data();
  gc.nrmX = setup.nrmX_.data(), gc.nrmY = setup.nrmY_.data(), gc.nrmZ = setup.nrmZ_.data();
  gc.depth = setup.depth_.data();
  if (ao->rowStride() != gc.stride) throw std::invalid_argument("LSAO: the output plane's layout differs");
  lsao::HorizonContext hc;
  hc.gc = &gc;
  hc.slices = slices;
  hc.steps = steps;
  hc.span = span;
  hc.radiusPx = float(s.radius * pxPerMetre);
  hc.falloff = s.falloff;
  hc.dirX = dirX.data(), hc.dirY = dirY.data();
  hc.towards = towards.data();
  hc.ao = ao->data();
  tbb::parallel_for(0, h, [&](int y) {
    steps > 0 && !reference ? lsao::HorizonRow(hc, y) : lsao::HorizonRowScalar(hc, y);
  });
}

void RenderScreenSpaceDiffuseReference(const GBuffer& gb, const FrameContext& frame, const LsaoSettings& settings,
                                       int slices, const Plane<uint32_t>& lit, Plane<float>* out[3]) {
  Lsao setup;
  setup.Setup(gb, frame, settings, true);
  const int w = frame.width, h = frame.height;
  const dmat4 viewFromClip = glm::inverse(frame.clipFromView);
  const lsao::FrameSetup fs = setup.frameSetup_;
  const size_t stride = size_t(setup.posX_.rowStride());
  if (lit.width() != w || lit.height() != h) throw std::invalid_argument("screen-space diffuse reference: the lit buffer's size differs");
  for (int k = 0; k < 3; ++k)
    if (out[k]->width() != w || out[k]->height() != h) out[k]->Allocate(w, h);
  const EvenSlices es = MakeEvenSlices(viewFromClip, w, h, slices);
  const double pxPerMetre = 0.5 * h * std::abs(frame.clipFromView[1][1]);
  const float radiusPx = float(settings.radius * pxPerMetre);
  const float* depth = setup.depth_.data();
  tbb::parallel_for(0, h, [&](int y) {
    const size_t row = size_t(y) * stride;
    for (int x = 0; x < w; ++x) {
      const size_t i = row + size_t(x);
      const Vec3f p = {setup.posX_.data()[i], setup.posY_.data()[i], setup.posZ_.data()[i]};
      for (int k = 0; k < 3; ++k) out[k]->data()[i] = 0.0f;
      if (!(p.z < 0.0f)) continue;
      const Vec3f n = {setup.nrmX_.data()[i], setup.nrmY_.data()[i], setup.nrmZ_.data()[i]};
      const Vec3f v = ViewDirection(fs, p);
      float maxSteps = float(w + h);
      if (settings.falloff) maxSteps = std::min(maxSteps, 8.0f * radiusPx / (fs.perspective ? -p.z : 1.0f));
      const int count = int(maxSteps) + 1;
      float open = 0.0f, e[3] = {0.0f, 0.0f, 0.0f};
      for (int di = 0; di < 2 * slices; ++di) {
        const int k = di / 2;
        const float weight = lsao::SliceWeight(v, es.towards[size_t(2 * k)], es.txy, es.span);
        lsao::SideFrame front;
        if (!lsao::MakeSide(v, es.towards[size_t(2 * k)], n, &front)) continue;
        const lsao::SideFrame f = di % 2 ? lsao::OtherSide(front) : front;
        if (di % 2 == 0) open += weight * lsao::UnoccludedSlice(front);
        float horizon = -f.sg, visible = lsao::SideVisibility(f, horizon);
        for (int t = 1; t <= count; ++t) {
          const float ox = float(x) - float(t) * es.dirX[size_t(di)], oy = float(y) - float(t) * es.dirY[size_t(di)];
          if (!(ox >= 0.0f && oy >= 0.0f && ox <= float(w - 1) && oy <= float(h - 1))) break;
          Vec3f o;
          if (!PointAt(depth, int(stride), w, h, setup.viewFromClip_, ox, oy, &o)) continue;
          float raw, fall;
          if (!lsao::CandidateRaw(f, p, o, fs.invRadius2, &raw, &fall) || !(raw > horizon)) continue;
          const float below = lsao::SideVisibility(f, raw);
          const float band = std::max(0.0f, visible - below) * fall * weight;
          float rgb[3];
          scalar::DecodeRgbe(lit.at(int(std::floor(ox + 0.5f)), int(std::floor(oy + 0.5f))), rgb);
          for (int c = 0; c < 3; ++c) e[c] += band * rgb[c];
          horizon = raw;
          visible = below;
        }
      }
      for (int c = 0; c < 3; ++c) out[c]->data()[i] = open > 0.0f ? bsdf::kPi * (e[c] / open) : 0.0f;
    }
  });
}

void lsao::HorizonRowScalar(const HorizonContext& hc, int y) {
  const GatherContext& c = *hc.gc;
  const int w = c.width, h = c.height;
  lsao::FrameSetup fs;
  fs.perspective = c.perspective;
  fs.orthoView = c.orthoView;
  const size_t row = size_t(y) * size_t(c.stride);
  for (int x = 0; x < w; ++x) {
    const Vec3f p = {c.posX[row + x], c.posY[row + x], c.posZ[row + x]};
    if (!(p.z < 0.0f)) {
      hc.ao[row + x] = 1.0f;
      continue;
    }
    const Vec3f n = {c.nrmX[row + x], c.nrmY[row + x], c.nrmZ[row + x]};
    const Vec3f v = ViewDirection(fs, p);
    const float projected = hc.radiusPx / (c.perspective ? -p.z : 1.0f);
    float maxSteps = float(w + h);
    if (hc.falloff) maxSteps = std::min(maxSteps, 8.0f * projected);
    const int count = hc.steps > 0 ? hc.steps : int(maxSteps) + 1;
    const float spacing = hc.steps > 0 ? 4.0f * projected / float(hc.steps) : 1.0f;
    const float first = hc.steps > 0 ? 0.5f * spacing : 1.0f;
    float sum = 0.0f, open = 0.0f;
    for (int di = 0; di < 2 * hc.slices; ++di) {
      const int k = di / 2;
      const float weight = lsao::SliceWeight(v, hc.towards[2 * k], c.txy, hc.span);
      lsao::SideFrame front;
      if (!lsao::MakeSide(v, hc.towards[2 * k], n, &front)) continue;
      const lsao::SideFrame f = di % 2 ? lsao::OtherSide(front) : front;
      if (di % 2 == 0) open += weight * lsao::UnoccludedSlice(front);
      const float unocc = c.falloffLerp ? 0.0f : lsao::SideVisibility(f, -f.sg);
      lsao::SideAccum acc = lsao::StartSide(f);
      for (int i = 0; i < count; ++i) {
        const float t = first + float(i) * spacing;
        const float ox = float(x) - t * hc.dirX[di], oy = float(y) - t * hc.dirY[di];
        if (!(ox >= 0.0f && oy >= 0.0f && ox <= float(w - 1) && oy <= float(h - 1))) break;
        Vec3f o;
        if (!PointAt(c.depth, c.stride, w, h, c.viewFromClip, ox, oy, &o)) continue;
        lsao::AddCandidate(f, p, o, c.invRadius2, c.falloffLerp, unocc, &acc);
      }
      sum += weight * lsao::FinishSide(f, c.falloffLerp, unocc, acc);
    }
    hc.ao[row + x] = std::min(std::max(open > 0.0f ? sum / open : 1.0f, 0.03f), 1.0f);
  }
}


void lsao::GatherRowScalar(const GatherContext& c, int y, int x0, int x1) {
  const int w = c.width;
  const size_t row = size_t(y) * size_t(c.stride);
  lsao::FrameSetup fs;
  fs.perspective = c.perspective;
  fs.orthoView = c.orthoView;
  const Vec3f txy = c.txy;
    for (int x = x0; x < x1; ++x) {
      const Vec3f p = {c.posX[row + x], c.posY[row + x], c.posZ[row + x]};
      int32_t* winner = c.winner ? c.winner + (row + size_t(x)) * kWinnerSlots : nullptr;
      float* winnerWeight = c.winner ? c.winnerWeight + (row + size_t(x)) * kWinnerSlots : nullptr;
      if (winner)
        for (int s = 0; s < kWinnerSlots; ++s) winner[s] = -1, winnerWeight[s] = 0.0f;
      if (!(p.z < 0.0f)) {
        c.partial[row + x] = c.unoccluded[row + x] = 1.0f;
        continue;
      }
      const Vec3f n = {c.nrmX[row + x], c.nrmY[row + x], c.nrmZ[row + x]};
      const Vec3f v = ViewDirection(fs, p);
      int sliceList[90];
      const int gathered = Lsao::GatheredSlices(x, y, c.slices, c.interleave, sliceList);
      float sum = 0.0f, open = 0.0f;
      for (int g = 0; g < gathered; ++g) {
        const int k = sliceList[g];
        const float weight = lsao::SliceWeight(v, c.towards[2 * k], txy, c.span[k]);
        lsao::SideFrame front;
        if (!lsao::MakeSide(v, c.towards[2 * k], n, &front)) continue;
        open += weight * lsao::UnoccludedSlice(front);
        for (int side = 0; side < 2; ++side) {
          const int di = 2 * k + side;
          const GatherDirection& d = c.dirs[di];
          const lsao::SideFrame f = side ? lsao::OtherSide(front) : front;
          const float unocc = c.falloffLerp ? 0.0f : lsao::SideVisibility(f, -f.sg);
          lsao::SideAccum acc = lsao::StartSide(f);
          int32_t best = -1;  // the winner's pixel
          auto consider = [&](int ox, int oy) {
            Vec3f o;
            if (!PixelAt(c, ox, oy, &o)) return;
            if (lsao::AddCandidate(f, p, o, c.invRadius2, c.falloffLerp, unocc, &acc)) best = oy * c.stride + ox;
          };
          // The nearest line of d and this pixel's parameter along it.
          const float major = float(d.majorX ? x : y), minor = float(d.majorX ? y : x);
          const float lineF = ((minor - d.slope * major) - d.interceptMin) / d.spacing;
          const int l = int(std::floor(lineF + 0.5f));
          if (l >= 0 && l < d.lines) {
            const int32_t* start = &c.lineStart[2 * (d.firstLine + uint32_t(l))];
            const float t = (major - float(start[0])) / d.stepMajor;
            const int j1 = int(std::ceil(t));
            // Entry j of line l is at offset + j lines + l (lsao.h).
            auto occ = [&](int j) { return c.occluders[d.offset + uint32_t(j) * uint32_t(d.lines) + uint32_t(l)]; };
            // The line passes up to spacing / 2 + 1/2 px beside the pixel, so its samples lie off
            // the pixel's slice by atan(offset / distance along the line): samples closer than
            // d.minAhead (6 px) along the line are skipped; the near-field sample covers that
            // range.
            int ox, oy;
            if (j1 >= 0 && j1 < d.samplesPerLine && occ(j1) != Lsao::kNoOccluder && t - float(occ(j1)) >= d.minAhead) {
              lsao::SamplePixel(d, start, occ(j1), &ox, &oy);
              consider(ox, oy);
            }
            // The previous sample's occluder: the hull's answer for a receiver one step back.
            if (j1 >= 1 && j1 - 1 < d.samplesPerLine && occ(j1 - 1) != Lsao::kNoOccluder &&
                (j1 >= d.samplesPerLine || occ(j1 - 1) != occ(j1))) {
              lsao::SamplePixel(d, start, occ(j1 - 1), &ox, &oy);
              consider(ox, oy);
            }
          }
          // The near-field sample, off the pixel grid: bilinear depth (a rounded pixel would lie
          // off the slice by up to 14 degrees, and a tilted plane would occlude itself).
          if (c.nearField > 0) {
            Vec3f o;
            const float fx = float(x) - c.nearField * d.dirX, fy = float(y) - c.nearField * d.dirY;
            // Its light: the nearest pixel's.
            if (PointAt(c.depth, c.stride, w, c.height, c.viewFromClip, fx, fy, &o) &&
                lsao::AddCandidate(f, p, o, c.invRadius2, c.falloffLerp, unocc, &acc))
              best = int(std::floor(fy + 0.5f)) * c.stride + int(std::floor(fx + 0.5f));
          }
          const float vis = lsao::FinishSide(f, c.falloffLerp, unocc, acc);
          sum += weight * vis;
          if (winner && g < 2 && best >= 0) {
            winner[2 * g + side] = best;
            winnerWeight[2 * g + side] = weight * lsao::OccludedPart(f, c.falloffLerp, acc, vis);
          }
        }
      }
      c.partial[row + x] = sum;
      c.unoccluded[row + x] = open;
    }
}

void lsao::SetupPixel(const SetupContext& c, int x, int y) {
  const size_t i = size_t(y) * size_t(c.strideF) + size_t(x);
  const float* m = c.viewFromClip;
  const float* rot = c.viewFromWorld;
  const float depth = c.depth[i];
  const bool valid = c.coverage[size_t(y) * size_t(c.strideB) + size_t(x)] != 0 && depth > 0.0f && depth <= 1.0f;
  c.validDepth[i] = valid ? depth : 0.0f;
  if (!valid) {
    c.posX[i] = c.posY[i] = 0.0f;
    c.posZ[i] = 1.0f;
    c.nrmX[i] = c.nrmY[i] = c.nrmZ[i] = 0.0f;
    return;
  }
  const float ndcX = lsao::PixelNdcX(x, c.width), ndcY = lsao::PixelNdcY(y, c.height);  // as in PointAt
  float v[4];
  for (int r = 2; r < 4; ++r) v[r] = ((m[r] * ndcX + m[4 + r] * ndcY) + m[8 + r] * depth) + m[12 + r];
  const float inv = 1.0f / v[3];
  const Vec3f p = lsao::PixelPoint(c.rayX, c.rayY, ndcX, ndcY, std::min(v[2] * inv, -1e-30f));
  c.posX[i] = p.x;
  c.posY[i] = p.y;
  c.posZ[i] = p.z;
  const float nx = c.normalX[i], ny = c.normalY[i], nz = c.normalZ[i];
  float n[3];
  for (int r = 0; r < 3; ++r) n[r] = (rot[r] * nx + rot[3 + r] * ny) + rot[6 + r] * nz;
  const float l2 = (n[0] * n[0] + n[1] * n[1]) + n[2] * n[2];
  const float il = l2 > 1e-12f ? 1.0f / std::sqrt(l2) : 0.0f;
  c.nrmX[i] = n[0] * il;
  c.nrmY[i] = n[1] * il;
  c.nrmZ[i] = l2 > 1e-12f ? n[2] * il : 1.0f;  // a missing normal faces the camera
}

void lsao::SetupRowScalar(const SetupContext& c, int y) {
  for (int x = 0; x < c.width; ++x) SetupPixel(c, x, y);
}

void lsao::SweepLinesScalar(const GatherContext& c, int di, int l0, int l1) {
  const GatherDirection& d = c.dirs[di];
  lsao::FrameSetup fs;
  fs.perspective = c.perspective;
  fs.orthoView = c.orthoView;
  const int kStack = c.stackSize;
  for (int l = l0; l < l1; ++l) {
    const int32_t* start = &c.lineStart[2 * (d.firstLine + uint32_t(l))];
    uint16_t* occ = &c.occluderOut[d.offset + uint32_t(l)];  // entry j at occ[j * d.lines]
    Vec3f stackPos[64];
    uint16_t stackIdx[64];
    int count = 0, top = 0;
    for (int j = 0; j < d.samplesPerLine; ++j) {
      int px, py;
      lsao::SamplePixel(d, start, j, &px, &py);
      occ[size_t(j) * size_t(d.lines)] = Lsao::kNoOccluder;
      Vec3f q;
      if (!PixelAt(c, px, py, &q)) continue;
      const Vec3f vq = ViewDirection(fs, q);
      for (int pops = 0; count >= 2 && pops < kStack - 1; ++pops) {
        const int second = (top + kStack - 1) % kStack;
        float cosTop, scoreTop, cosSecond, scoreSecond;
        lsao::SweepScore(q, vq, stackPos[top], c.bias, c.invRadius2, &cosTop, &scoreTop);
        lsao::SweepScore(q, vq, stackPos[second], c.bias, c.invRadius2, &cosSecond, &scoreSecond);
        if (!(cosTop <= cosSecond + 1e-3f && scoreTop <= scoreSecond + 1e-3f)) break;
        top = second;
        --count;
      }
      if (count > 0) occ[size_t(j) * size_t(d.lines)] = stackIdx[top];
      top = count > 0 ? (top + 1) % kStack : top;
      stackPos[top] = q;
      stackIdx[top] = uint16_t(j);
      count = std::min(count + 1, kStack);
    }
  }
}

float lsao::FilterPixel(const GatherContext& c, int x, int y) {
  const size_t i = size_t(y) * size_t(c.stride) + size_t(x);
  const Vec3f p = {c.posX[i], c.posY[i], c.posZ[i]};
  if (!(p.z < 0.0f)) return 1.0f;
  float value = c.unoccluded[i] > 0.0f ? c.partial[i] / c.unoccluded[i] : 1.0f;
  if (c.filter) {
    const Vec3f n = {c.nrmX[i], c.nrmY[i], c.nrmZ[i]};
    const float tau = 0.02f * -p.z;
    float sumU = 0.0f, sumV = 0.0f;
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        const int qx = x + dx, qy = y + dy;
        if (qx < 0 || qy < 0 || qx >= c.width || qy >= c.height) continue;
        const size_t j = size_t(qy) * size_t(c.stride) + size_t(qx);
        float wgt;
        if (!lsao::FilterTap(p, n, Vec3f{c.posX[j], c.posY[j], c.posZ[j]}, Vec3f{c.nrmX[j], c.nrmY[j], c.nrmZ[j]}, tau,
                             dx == 0 && dy == 0, &wgt))
          continue;
        sumU += wgt * c.unoccluded[j];
        sumV += wgt * c.partial[j];
      }
    value = sumU > 0.0f ? sumV / sumU : 1.0f;
  }
  return std::min(std::max(value, 0.03f), 1.0f);
}

void lsao::FilterRowScalar(const GatherContext& c, int y) {
  for (int x = 0; x < c.width; ++x) c.ao[size_t(y) * size_t(c.stride) + size_t(x)] = FilterPixel(c, x, y);
}

void Lsao::Setup(const GBuffer& gb, const FrameContext& frame, const LsaoSettings& s, bool reference) {
  if (const std::string e = s.Validate(); !e.empty()) throw std::invalid_argument("LSAO: " + e);
  if (gb.width != frame.width || gb.height != frame.height) throw std::invalid_argument("LSAO: G-buffer and frame sizes differ");
  const int w = frame.width, h = frame.height;
  for (Plane<float>* p : {&posX_, &posY_, &posZ_, &nrmX_, &nrmY_, &nrmZ_, &partial_, &unoccluded_, &depth_})
    if (p->width() != w || p->height() != h) p->Allocate(w, h);

  lsao::FrameSetup& fs = frameSetup_;
  fs = lsao::FrameSetup{};
  fs.width = w;
  fs.height = h;
  fs.invRadius2 = s.falloff ? float(1.0 / (s.radius * s.radius)) : 0.0f;
  fs.bias = s.tangentBias;
  const dmat4 viewFromClip = glm::inverse(frame.clipFromView);
  fs.perspective = std::abs(frame.clipFromView[2][3]) > 0.5;  // w_clip = -z_view
  if (!fs.perspective) {
    const glm::dvec4 a = viewFromClip * glm::dvec4(0, 0, 1, 1), b = viewFromClip * glm::dvec4(0, 0, 0, 1);
    const dvec3 towardsCamera = glm::normalize(dvec3(a) / a.w - dvec3(b) / b.w);
    fs.orthoView = {float(towardsCamera.x), float(towardsCamera.y), float(towardsCamera.z)};
  }
  // PixelPoint's constants: clip x = P00 x + P20 z + P30, clip y = P11 y + P21 z + P31 and
  // clip w = P23 z + P33 (P[column][row]), so x = z (ndcX P23 - P20) / P00 + (ndcX P33 - P30) / P00.
  const dmat4& P = frame.clipFromView;
  if (P[1][0] != 0 || P[0][1] != 0 || P[0][3] != 0 || P[1][3] != 0 || P[0][0] == 0 || P[1][1] == 0)
    throw std::invalid_argument("LSAO: the projection mixes view x and y (only perspective and orthographic ones)");
  const double rx[4] = {P[2][3] / P[0][0], -P[2][0] / P[0][0], P[3][3] / P[0][0], -P[3][0] / P[0][0]};
  const double ry[4] = {P[2][3] / P[1][1], -P[2][1] / P[1][1], P[3][3] / P[1][1], -P[3][1] / P[1][1]};
  for (int k = 0; k < 4; ++k) rayX_[k] = float(rx[k]), rayY_[k] = float(ry[k]);
  // Positions and normals in view space; z = +1 marks pixels without geometry (valid points
  // have z < 0).
  float* m = viewFromClip_;
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r) m[c * 4 + r] = float(viewFromClip[c][r]);
  float rot[9];
  for (int c = 0; c < 3; ++c)
    for (int r = 0; r < 3; ++r) rot[c * 3 + r] = float(frame.viewFromWorld[c][r]);
  lsao::SetupContext sc;
  sc.width = w;
  sc.height = h;
  sc.strideF = posX_.rowStride();
  sc.strideB = gb.coverage.rowStride();
  if (gb.depth.rowStride() != sc.strideF || depth_.rowStride() != sc.strideF)
    throw std::invalid_argument("LSAO: plane layouts differ");
  sc.depth = gb.depth.data(), sc.normalX = gb.normalX.data(), sc.normalY = gb.normalY.data();
  sc.normalZ = gb.normalZ.data(), sc.coverage = gb.coverage.data();
  sc.viewFromClip = m;
  std::copy(rot, rot + 9, sc.viewFromWorld);
  std::copy(rayX_, rayX_ + 4, sc.rayX);
  std::copy(rayY_, rayY_ + 4, sc.rayY);
  sc.posX = posX_.data(), sc.posY = posY_.data(), sc.posZ = posZ_.data();
  sc.nrmX = nrmX_.data(), sc.nrmY = nrmY_.data(), sc.nrmZ = nrmZ_.data();
  sc.validDepth = depth_.data();
  tbb::parallel_for(0, h, [&](int y) {
    TraceTask task("lsao.setup");
    reference ? lsao::SetupRowScalar(sc, y) : lsao::SetupRow(sc, y);
  });
}

void lsao::DownsamplePixel(const DownsampleContext& c, int X, int Y) {
  float d[4], n[4][3];
  bool valid[4];
  int nearest = -1;
  for (int k = 0; k < 4; ++k) {
    const size_t i = size_t(2 * Y + (k >> 1)) * size_t(c.stride) + size_t(2 * X + (k & 1));
    d[k] = c.depth[i];
    valid[k] = c.coverage[size_t(2 * Y + (k >> 1)) * size_t(c.strideB) + size_t(2 * X + (k & 1))] != 0 && d[k] > 0.0f &&
               d[k] <= 1.0f;
    n[k][0] = c.nx[i], n[k][1] = c.ny[i], n[k][2] = c.nz[i];
    if (valid[k] && (nearest < 0 || d[k] > d[nearest])) nearest = k;
  }
  float depth = 0.0f, nx = 0.0f, ny = 0.0f, nz = 0.0f;
  if (nearest >= 0) {
    depth = d[nearest], nx = n[nearest][0], ny = n[nearest][1], nz = n[nearest][2];
    const float skew = std::abs((d[0] + d[3]) - (d[1] + d[2]));
    if (valid[0] && valid[1] && valid[2] && valid[3] && skew <= 1e-4f * d[nearest]) {
      depth = ((d[0] + d[1]) + (d[2] + d[3])) * 0.25f;
      const float sx = (n[0][0] + n[1][0]) + (n[2][0] + n[3][0]), sy = (n[0][1] + n[1][1]) + (n[2][1] + n[3][1]);
      const float sz = (n[0][2] + n[1][2]) + (n[2][2] + n[3][2]);
      const float l2 = (sx * sx + sy * sy) + sz * sz;
      if (l2 > 1e-12f) {
        const float il = 1.0f / std::sqrt(l2);
        nx = sx * il, ny = sy * il, nz = sz * il;
      }
    }
  }
  const size_t o = size_t(Y) * size_t(c.strideHalf) + size_t(X);
  c.outDepth[o] = depth;
  c.outNx[o] = nx, c.outNy[o] = ny, c.outNz[o] = nz;
  c.outCoverage[size_t(Y) * size_t(c.strideHalfB) + size_t(X)] = nearest >= 0 ? 1 : 0;
}

void lsao::DownsampleRowScalar(const DownsampleContext& c, int Y) {
  for (int X = 0; X < c.halfWidth; ++X) DownsamplePixel(c, X, Y);
}

uint32_t lsao::DownsampleLit(const uint32_t* r0, const uint32_t* r1, int X) {
  float sum[3] = {0.0f, 0.0f, 0.0f};
  const uint32_t v[4] = {r0[2 * X], r0[2 * X + 1], r1[2 * X], r1[2 * X + 1]};
  for (int k = 0; k < 4; ++k) {
    float rgb[3];
    scalar::DecodeRgbe(v[k], rgb);
    for (int c = 0; c < 3; ++c) sum[c] += rgb[c];
  }
  return scalar::EncodeRgbe(sum[0] * 0.25f, sum[1] * 0.25f, sum[2] * 0.25f);
}

void lsao::DownsampleLitRowScalar(const uint32_t* r0, const uint32_t* r1, uint32_t* out, int halfWidth) {
  for (int X = 0; X < halfWidth; ++X) out[X] = DownsampleLit(r0, r1, X);
}

void Lsao::Run(const GBuffer& gb, const FrameContext& frame, const LsaoSettings& s, Plane<float>* ao, LsaoStats* stats,
               bool reference) {
  LsaoStats st;
  const auto t0 = Clock::now();
  Setup(gb, frame, s, reference);
  const int w = frame.width, h = frame.height;
  if (ao->width() != w || ao->height() != h) ao->Allocate(w, h);
  halfMode_ = s.halfResolution && w % 2 == 0 && h % 2 == 0 && w >= 4 && h >= 4;
  if (halfMode_) {
    // The half-size G-buffer: each 2x2 block's depth and normal averaged where its 4 pixels are
    // on one plane (d00 + d11 = d01 + d10 to 1e-4 of the largest: reversed-Z depth is affine on a
    // plane, so the mean is the depth at the block's centre, the half pixel's), else its nearest
    // pixel's (largest reversed-Z depth); no geometry where none of the 4 has any.
    const int hw = w / 2, hh = h / 2;
    if (halfGb_.width != hw || halfGb_.height != hh) halfGb_.Allocate(hw, hh);
    lsao::DownsampleContext dc;
    dc.halfWidth = hw, dc.halfHeight = hh;
    dc.stride = gb.depth.rowStride(), dc.strideB = gb.coverage.rowStride();
    dc.strideHalf = halfGb_.depth.rowStride(), dc.strideHalfB = halfGb_.coverage.rowStride();
    dc.depth = gb.depth.data(), dc.nx = gb.normalX.data(), dc.ny = gb.normalY.data(), dc.nz = gb.normalZ.data();
    dc.coverage = gb.coverage.data();
    dc.outDepth = halfGb_.depth.data(), dc.outNx = halfGb_.normalX.data(), dc.outNy = halfGb_.normalY.data();
    dc.outNz = halfGb_.normalZ.data(), dc.outCoverage = halfGb_.coverage.data();
    tbb::parallel_for(0, hh, [&](int Y) {
      TraceTask task("lsao.downsample");
      reference ? lsao::DownsampleRowScalar(dc, Y) : lsao::DownsampleRow(dc, Y);
    });
    const auto tDown = Clock::now();
    halfFrame_ = FrameContext::Make(frame.camera, hw, hh, frame.frameIndex);
    LsaoSettings hs = s;
    hs.halfResolution = false;
    if (!half_) half_ = std::make_unique<Lsao>();
    LsaoStats hst;
    half_->Run(halfGb_, halfFrame_, hs, &halfAo_, &hst, reference);
    const auto t1 = Clock::now();
    const Plane<float>* in[1] = {&halfAo_};
    Plane<float>* out[1] = {ao};
    Upsample(in, out, 1, 1.0f, reference);
    hst.setupMs += Ms(t0, tDown);              // the full-size set-up and the downsample
    hst.filterMs += Ms(t1, Clock::now());      // the upsample
    diffuseReady_ = s.diffuse;
    if (stats) *stats = hst;
    return;
  }
  const lsao::FrameSetup& fs = frameSetup_;
  const dmat4 viewFromClip = glm::inverse(frame.clipFromView);
  const float* m = viewFromClip_;

  // Directions and lines.
  const int slices = s.directions / 2;
  directions_.assign(size_t(s.directions), lsao::GatherDirection{});
  std::vector<Vec3f> towardsOccluders(size_t(s.directions));
  size_t total = 0;
  uint32_t lineCount = 0;
  for (int k = 0; k < slices; ++k) {
    const double theta = 3.14159265358979323846 * (k + 0.5) / slices;
    const double c = std::cos(theta), sn = std::sin(theta);
    const double scale = s.stepPixels / std::max(std::abs(c), std::abs(sn));
    const int ix = int(std::lround(c * scale)), iy = int(std::lround(sn * scale));
    for (int side = 0; side < 2; ++side) {
      lsao::GatherDirection& d = directions_[size_t(2 * k + side)];
      d.stepX = side ? -ix : ix;
      d.stepY = side ? -iy : iy;
      const double len = std::sqrt(double(ix) * ix + double(iy) * iy);
      d.dirX = float(d.stepX / len);
      d.dirY = float(d.stepY / len);
      d.majorX = std::abs(ix) >= std::abs(iy) ? 1 : 0;
      const int major = d.majorX ? d.stepX : d.stepY, minor = d.majorX ? d.stepY : d.stepX;
      const int sizeMajor = d.majorX ? w : h, sizeMinor = d.majorX ? h : w;
      d.stepMajorI = major;
      d.stepMinorI = minor;
      d.stepMajor = float(major);
      d.slope = float(minor) / float(major);
      d.spacing = float(s.lineSpacing);
      const float m0 = 0.0f, m1 = -d.slope * float(sizeMajor - 1);
      const float lo = std::min(m0, m1), hi = std::max(float(sizeMinor - 1), float(sizeMinor - 1) + m1);
      d.interceptMin = std::floor(lo);
      d.lines = int(std::floor((hi - d.interceptMin) / d.spacing)) + 2;
      d.majorStart = float(major > 0 ? 0 : sizeMajor - 1);
      d.samplesPerLine = (sizeMajor - 1) / std::abs(major) + 1;
      // 6 pixels along the line: the line passes up to spacing / 2 + 1/2 = 1.5 px beside the
      // pixel, so a nearer sample lies more than atan(1.5 / 6) = 14 degrees off the pixel's
      // slice (5 px let a grazing plane occlude itself: 0.970 instead of 0.986).
      d.minAhead = 6.0f / std::abs(d.stepMajor);
      d.offset = uint32_t(total);
      d.firstLine = lineCount;
      total += size_t(d.lines) * size_t(d.samplesPerLine);
      lineCount += uint32_t(d.lines);
      // Occluders lie towards -d on screen.
      towardsOccluders[size_t(2 * k + side)] = ScreenStepInView(viewFromClip, w, h, -d.dirX, -d.dirY);
    }
  }
  // Each slice's span of screen angle: half the gap to each neighbour (cyclic over pi).
  std::vector<float> span(static_cast<size_t>(slices));
  {
    std::vector<double> angle(static_cast<size_t>(slices));
    for (int k = 0; k < slices; ++k) {
      const lsao::GatherDirection& d = directions_[size_t(2 * k)];
      angle[size_t(k)] = std::atan2(double(d.stepY), double(d.stepX));
      if (angle[size_t(k)] < 0) angle[size_t(k)] += 3.14159265358979323846;
    }
    for (int k = 0; k < slices; ++k) {
      const double prev = k > 0 ? angle[size_t(k - 1)] : angle[size_t(slices - 1)] - 3.14159265358979323846;
      const double next = k + 1 < slices ? angle[size_t(k + 1)] : angle[0] + 3.14159265358979323846;
      span[size_t(k)] = float(0.5 * (next - prev));
    }
  }
  const Vec3f tx = ScreenStepInView(viewFromClip, w, h, 1, 0), ty = ScreenStepInView(viewFromClip, w, h, 0, 1);
  const Vec3f txy = lsao::Cross(tx, ty);
  // Line starts: the jitter is a whole number of pixels below one step, the start the pixel
  // nearest to the regular line there (exact integer arithmetic, the same on every target).
  lineStart_.resize(2 * size_t(lineCount));
  for (size_t d = 0; d < directions_.size(); ++d) {
    const lsao::GatherDirection& g = directions_[d];
    const int64_t stepAbs = std::abs(g.stepMajorI);
    for (int l = 0; l < g.lines; ++l) {
      const int64_t jitterPx = std::min<int64_t>(stepAbs - 1, int64_t(LineJitter(int(d), l, frame.frameIndex) * float(stepAbs)));
      const int64_t major0 = int64_t(g.majorStart) + (g.stepMajorI > 0 ? jitterPx : -jitterPx);
      // round(stepMinor major0 / stepMajor), halves up, in integers.
      const int64_t num = 2 * int64_t(g.stepMinorI) * major0 * (g.stepMajorI > 0 ? 1 : -1) + stepAbs;
      const int64_t den = 2 * stepAbs;
      const int64_t rounded = num >= 0 ? num / den : -((-num + den - 1) / den);
      const size_t at = 2 * (size_t(g.firstLine) + size_t(l));
      lineStart_[at] = int32_t(major0);
      lineStart_[at + 1] = int32_t(int64_t(g.interceptMin) + int64_t(l) * int64_t(g.spacing) + rounded);
    }
  }
  st.lines = lineCount;
  const auto t1 = Clock::now();

  occluders_.resize(total + 2, kNoOccluder);  // the SIMD kernel reads 4 bytes at a time
  lsao::GatherContext gc;
  gc.width = w;
  gc.height = h;
  gc.stride = posX_.rowStride();
  gc.slices = slices;
  gc.interleave = s.interleave;
  gc.falloffLerp = s.falloffLerp;
  gc.perspective = fs.perspective;
  gc.nearField = s.nearFieldPixels;
  gc.invRadius2 = fs.invRadius2;
  gc.orthoView = fs.orthoView;
  gc.txy = txy;
  gc.viewFromClip = m;
  std::copy(rayX_, rayX_ + 4, gc.rayX);
  std::copy(rayY_, rayY_ + 4, gc.rayY);
  gc.posX = &posX_.at(0, 0), gc.posY = &posY_.at(0, 0), gc.posZ = &posZ_.at(0, 0);
  gc.nrmX = &nrmX_.at(0, 0), gc.nrmY = &nrmY_.at(0, 0), gc.nrmZ = &nrmZ_.at(0, 0);
  gc.depth = &depth_.at(0, 0);
  gc.occluders = occluders_.data();
  gc.occluderOut = occluders_.data();
  gc.bias = fs.bias;
  gc.stackSize = s.stackSize;
  gc.lineStart = lineStart_.data();
  gc.dirs = directions_.data();
  gc.towards = towardsOccluders.data();
  gc.span = span.data();
  gc.partial = &partial_.at(0, 0);
  gc.unoccluded = &unoccluded_.at(0, 0);
  diffuseReady_ = s.diffuse;
  facing_ = s.diffuseFacing;
  filtered_ = s.filter;
  if (s.diffuse) {
    winner_.resize(size_t(gc.stride) * size_t(h) * lsao::kWinnerSlots);
    winnerWeight_.resize(winner_.size());
    gc.winner = winner_.data();
    gc.winnerWeight = winnerWeight_.data();
  }
  // Sweep: tasks of 64 lines of one direction; the SIMD kernel walks a gang of lines in lock step
  // (the CPU analogue of one GPU thread per line).
  std::vector<std::pair<int, int>> tasks;  // (direction, first line)
  for (size_t d = 0; d < directions_.size(); ++d)
    for (int l = 0; l < directions_[d].lines; l += 64) tasks.emplace_back(int(d), l);
  tbb::parallel_for(size_t(0), tasks.size(), [&](size_t t) {
    TraceTask task("lsao.sweep");
    const int di = tasks[t].first, l0 = tasks[t].second, l1 = std::min(l0 + 64, directions_[size_t(di)].lines);
    reference ? lsao::SweepLinesScalar(gc, di, l0, l1) : lsao::SweepLines(gc, di, l0, l1);
  });
  const auto t2 = Clock::now();

  // Gather: each pixel's directions (4 with the interleave), the occluder of its nearest line's
  // next sample, the occluder of its previous sample, and the near-field sample.
  // In tiles of 96 x 16 pixels: a tile reads a few cache lines of each direction's occluders
  // and positions, where a whole row reads about a megabyte (about 1.15x faster than rows).
  constexpr int kTileW = 96, kTileH = 16;
  const int tilesX = (w + kTileW - 1) / kTileW, tilesY = (h + kTileH - 1) / kTileH;
  tbb::parallel_for(0, tilesX * tilesY, [&](int t) {
    TraceTask task("lsao.gather");
    const int x0 = (t % tilesX) * kTileW, x1 = std::min(x0 + kTileW, w);
    const int y0 = (t / tilesX) * kTileH, y1 = std::min(y0 + kTileH, h);
    for (int y = y0; y < y1; ++y) reference ? lsao::GatherRowScalar(gc, y, x0, x1) : lsao::GatherRow(gc, y, x0, x1);
  });
  const auto t3 = Clock::now();

  // The 3x3 depth- and normal-aware box filter; sky pixels neither receive nor give.
  gc.filter = s.filter;
  gc.ao = &ao->at(0, 0);
  if (ao->rowStride() != gc.stride) throw std::invalid_argument("LSAO: the output plane's layout differs");
  tbb::parallel_for(0, h, [&](int y) {
    TraceTask task("lsao.filter");
    reference ? lsao::FilterRowScalar(gc, y) : lsao::FilterRow(gc, y);
  });
  const auto t4 = Clock::now();
  st.setupMs = Ms(t0, t1);
  st.sweepMs = Ms(t1, t2);
  st.gatherMs = Ms(t2, t3);
  st.filterMs = Ms(t3, t4);
  st.lineSamples = total;
  if (stats) *stats = st;
}

void lsao::DiffuseRawRowScalar(const DiffuseContext& c, int y) {
  const size_t row = size_t(y) * size_t(c.stride);
  for (int x = 0; x < c.width; ++x) {
    const size_t i = row + size_t(x);
    float sum[3] = {0.0f, 0.0f, 0.0f};
    for (int s = 0; s < kWinnerSlots; ++s) {
      const int32_t o = c.winner[i * kWinnerSlots + size_t(s)];
      if (o < 0) continue;
      float wgt = c.winnerWeight[i * kWinnerSlots + size_t(s)];
      if (c.facing) {
        const Vec3f w = {c.posX[o] - c.posX[i], c.posY[o] - c.posY[i], c.posZ[o] - c.posZ[i]};
        const float len2 = lsao::Dot(w, w);
        const float cosO = -lsao::Dot(w, Vec3f{c.nrmX[o], c.nrmY[o], c.nrmZ[o]}) / std::sqrt(std::max(len2, 1e-20f));
        wgt = wgt * std::max(0.0f, cosO);
      }
      float rgb[3];
      scalar::DecodeRgbe(c.lit[o], rgb);
      if (c.maxLit > 0.0f) {
        const float m = std::max(std::max(rgb[0], rgb[1]), rgb[2]);
        const float sc = m > c.maxLit ? c.maxLit / m : 1.0f;
        for (float& v : rgb) v = v * sc;
      }
      for (int k = 0; k < 3; ++k) sum[k] += wgt * rgb[k];
    }
    for (int k = 0; k < 3; ++k) c.raw[k][i] = sum[k];
  }
}

void lsao::DiffuseFilterPixel(const DiffuseContext& c, int x, int y, bool second) {
  using bsdf::kPi;
  const size_t i = size_t(y) * size_t(c.stride) + size_t(x);
  const Vec3f p = {c.posX[i], c.posY[i], c.posZ[i]};
  const int step = second ? 3 : 1;
  const float* in[4] = {second ? c.sum[0] : c.raw[0], second ? c.sum[1] : c.raw[1], second ? c.sum[2] : c.raw[2],
                        second ? c.sum[3] : c.unoccluded};
  float acc[4] = {0.0f, 0.0f, 0.0f, 0.0f};
  if (p.z < 0.0f) {
    const Vec3f n = {c.nrmX[i], c.nrmY[i], c.nrmZ[i]};
    const float tau = (0.02f * -p.z) * float(step);
    const int reach = c.filter ? 1 : 0;
    for (int dy = -reach; dy <= reach; ++dy)
      for (int dx = -reach; dx <= reach; ++dx) {
        const int qx = x + dx * step, qy = y + dy * step;
        if (qx < 0 || qy < 0 || qx >= c.width || qy >= c.height) continue;
        const size_t j = size_t(qy) * size_t(c.stride) + size_t(qx);
        float wgt;
        if (!lsao::FilterTap(p, n, Vec3f{c.posX[j], c.posY[j], c.posZ[j]}, Vec3f{c.nrmX[j], c.nrmY[j], c.nrmZ[j]}, tau,
                             dx == 0 && dy == 0, &wgt))
          continue;
        for (int k = 0; k < 4; ++k) acc[k] += wgt * in[k][j];
      }
  }
  if (!second) {
    for (int k = 0; k < 4; ++k) c.sum[k][i] = acc[k];
  } else {
    for (int k = 0; k < 3; ++k) c.out[k][i] = acc[3] > 0.0f ? kPi * (acc[k] / acc[3]) : 0.0f;
  }
}

void lsao::DiffuseFilterRowScalar(const DiffuseContext& c, int y, bool second) {
  for (int x = 0; x < c.width; ++x) DiffuseFilterPixel(c, x, y, second);
}

void lsao::UpsamplePixel(const UpsampleContext& c, int x, int y) {
  const size_t i = size_t(y) * size_t(c.stride) + size_t(x);
  const Vec3f p = {c.posX[i], c.posY[i], c.posZ[i]};
  float value[3] = {c.fallback, c.fallback, c.fallback};
  if (p.z < 0.0f) {
    const Vec3f n = {c.nrmX[i], c.nrmY[i], c.nrmZ[i]};
    const float fx = float(x) * 0.5f - 0.25f, fy = float(y) * 0.5f - 0.25f;
    const float x0f = std::floor(fx), y0f = std::floor(fy);
    const float tx = fx - x0f, ty = fy - y0f;
    const int x0 = int(x0f), y0 = int(y0f);
    const float tau = 0.04f * -p.z;
    float sumW = 0.0f, sum[3] = {0.0f, 0.0f, 0.0f}, bestDist = 3.4e38f;
    int best = -1;
    for (int k = 0; k < 4; ++k) {
      const int qx = std::min(std::max(x0 + (k & 1), 0), c.halfWidth - 1);
      const int qy = std::min(std::max(y0 + (k >> 1), 0), c.halfHeight - 1);
      const size_t j = size_t(qy) * size_t(c.strideHalf) + size_t(qx);
      const Vec3f q = {c.hPosX[j], c.hPosY[j], c.hPosZ[j]};
      if (!(q.z < 0.0f)) continue;
      const float dist = std::abs(lsao::Dot(n, lsao::Sub(q, p)));
      if (dist < bestDist) bestDist = dist, best = int(j);
      float wn;
      if (!lsao::FilterTap(p, n, q, Vec3f{c.hNrmX[j], c.hNrmY[j], c.hNrmZ[j]}, tau, false, &wn)) continue;
      const float b = ((k & 1) ? tx : 1.0f - tx) * ((k >> 1) ? ty : 1.0f - ty);
      const float wgt = b * wn;
      sumW += wgt;
      for (int ch = 0; ch < c.channels; ++ch) sum[ch] += wgt * c.in[ch][j];
    }
    for (int ch = 0; ch < c.channels; ++ch)
      value[ch] = sumW > 0.0f ? sum[ch] / sumW : best >= 0 ? c.in[ch][best] : c.fallback;
  }
  for (int ch = 0; ch < c.channels; ++ch) c.out[ch][i] = value[ch];
}

void lsao::UpsampleRowScalar(const UpsampleContext& c, int y) {
  for (int x = 0; x < c.width; ++x) UpsamplePixel(c, x, y);
}

void Lsao::Upsample(const Plane<float>* const in[], Plane<float>* const out[], int channels, float fallback,
                    bool reference) const {
  lsao::UpsampleContext uc;
  uc.width = posX_.width(), uc.height = posX_.height(), uc.stride = posX_.rowStride();
  uc.halfWidth = half_->posX_.width(), uc.halfHeight = half_->posX_.height(), uc.strideHalf = half_->posX_.rowStride();
  uc.posX = posX_.data(), uc.posY = posY_.data(), uc.posZ = posZ_.data();
  uc.nrmX = nrmX_.data(), uc.nrmY = nrmY_.data(), uc.nrmZ = nrmZ_.data();
  uc.hPosX = half_->posX_.data(), uc.hPosY = half_->posY_.data(), uc.hPosZ = half_->posZ_.data();
  uc.hNrmX = half_->nrmX_.data(), uc.hNrmY = half_->nrmY_.data(), uc.hNrmZ = half_->nrmZ_.data();
  uc.channels = channels;
  uc.fallback = fallback;
  for (int k = 0; k < channels; ++k) {
    if (in[k]->rowStride() != uc.strideHalf || out[k]->rowStride() != uc.stride)
      throw std::invalid_argument("LSAO: the upsample's plane layouts differ");
    uc.in[k] = in[k]->data();
    uc.out[k] = out[k]->data();
  }
  tbb::parallel_for(0, uc.height, [&](int y) {
    TraceTask task("lsao.upsample");
    reference ? lsao::UpsampleRowScalar(uc, y) : lsao::UpsampleRow(uc, y);
  });
}

void Lsao::ResolveDiffuse(const Plane<uint32_t>& lit, Plane<float>* ss[3], LsaoStats* stats, bool reference,
                          float maxLit) {
  if (!diffuseReady_) throw std::invalid_argument("LSAO: ResolveDiffuse needs a Run with settings.diffuse");
  const auto t0 = Clock::now();
  const int w = posX_.width(), h = posX_.height();
  if (halfMode_) {
    // The half-size lit buffer: each 2x2 block's mean radiance (the blocks the half run's
    // winners stand for), resolved there and upsampled.
    const int hw = w / 2, hh = h / 2;
    if (lit.width() != w || lit.height() != h) throw std::invalid_argument("LSAO: the lit buffer's size differs from the frame's");
    if (halfLit_.width() != hw || halfLit_.height() != hh) halfLit_.Allocate(hw, hh);
    tbb::parallel_for(0, hh, [&](int Y) {
      TraceTask task("lsao.downsample");
      const uint32_t* r0 = lit.data() + size_t(2 * Y) * size_t(lit.rowStride());
      const uint32_t* r1 = r0 + lit.rowStride();
      uint32_t* out = halfLit_.data() + size_t(Y) * size_t(halfLit_.rowStride());
      reference ? lsao::DownsampleLitRowScalar(r0, r1, out, hw) : lsao::DownsampleLitRow(r0, r1, out, hw);
    });
    Plane<float>* hs[3] = {&halfSs_[0], &halfSs_[1], &halfSs_[2]};
    half_->ResolveDiffuse(halfLit_, hs, nullptr, reference, maxLit);
    for (int k = 0; k < 3; ++k)
      if (ss[k]->width() != w || ss[k]->height() != h) ss[k]->Allocate(w, h);
    const Plane<float>* in[3] = {&halfSs_[0], &halfSs_[1], &halfSs_[2]};
    Upsample(in, ss, 3, 0.0f, reference);
    if (stats) stats->diffuseMs = Ms(t0, Clock::now());
    return;
  }
  lsao::DiffuseContext dc;
  dc.width = w;
  dc.height = h;
  dc.stride = posX_.rowStride();
  if (lit.width() != w || lit.height() != h || lit.rowStride() != dc.stride)
    throw std::invalid_argument("LSAO: the lit buffer's layout differs from the frame's");
  dc.lit = lit.data();
  for (int k = 0; k < 3; ++k) {
    if (ssRaw_[k].width() != w || ssRaw_[k].height() != h) ssRaw_[k].Allocate(w, h);
    if (ssSum_[k].width() != w || ssSum_[k].height() != h) ssSum_[k].Allocate(w, h);
    if (ss[k]->width() != w || ss[k]->height() != h) ss[k]->Allocate(w, h);
    if (ss[k]->rowStride() != dc.stride) throw std::invalid_argument("LSAO: the output plane's layout differs");
    dc.raw[k] = ssRaw_[k].data();
    dc.sum[k] = ssSum_[k].data();
    dc.out[k] = ss[k]->data();
  }
  dc.posX = posX_.data(), dc.posY = posY_.data(), dc.posZ = posZ_.data();
  dc.nrmX = nrmX_.data(), dc.nrmY = nrmY_.data(), dc.nrmZ = nrmZ_.data();
  dc.unoccluded = unoccluded_.data();
  if (ssSum_[3].width() != w || ssSum_[3].height() != h) ssSum_[3].Allocate(w, h);
  dc.sum[3] = ssSum_[3].data();
  dc.winner = winner_.data();
  dc.winnerWeight = winnerWeight_.data();
  dc.filter = filtered_;
  dc.facing = facing_;
  dc.maxLit = maxLit;
  tbb::parallel_for(0, h, [&](int y) {
    TraceTask task("lsao.diffuse");
    reference ? lsao::DiffuseRawRowScalar(dc, y) : lsao::DiffuseRawRow(dc, y);
  });
  for (const bool second : {false, true})
    tbb::parallel_for(0, h, [&](int y) {
      TraceTask task("lsao.diffuse_filter");
      reference ? lsao::DiffuseFilterRowScalar(dc, y, second) : lsao::DiffuseFilterRow(dc, y, second);
    });
  if (stats) stats->diffuseMs = Ms(t0, Clock::now());
}

}  // namespace gloam
