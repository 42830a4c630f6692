#pragma once
// Bit masks of kinematically driven degrees of freedom (velocity is set by a
// constraint or drive, not integrated from forces). No Kokkos here: the scene
// reader's action table uses them too.

namespace cntdem {

enum DofBits : int {
  kDofX = 1,
  kDofY = 2,
  kDofZ = 4,
  kDofRx = 8,
  kDofRy = 16,
  kDofRz = 32,
  kDofTranslation = kDofX | kDofY | kDofZ,
  kDofRotation = kDofRx | kDofRy | kDofRz,
  kDofAll = kDofTranslation | kDofRotation
};

}  // namespace cntdem
