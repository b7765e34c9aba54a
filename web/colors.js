// One colour per obstacle (scene and plots agree), and the pseudo-distance colour ramp.

export const OBSTACLE_COLORS = ['#4e9af1', '#f1a14e', '#59c27a', '#c77dde', '#e8d15a', '#5ad1d8', '#e07aa6', '#9aa6b8', '#b3e05a', '#d98b5f'];
// One per joint, up to the 12 an arm may have (a plot shows those the frames carry).
export const JOINT_COLORS = ['#e6194b', '#3cb44b', '#4363d8', '#f58231', '#911eb4', '#42d4f4', '#f032e6', '#bfef45', '#9a6324', '#469990', '#dcbeff', '#800000'];
export const ALARM = '#ff2a2a';
/** A key point the server reports no d̂ for. */
export const UNREPORTED = '#8a93a0';

export const obstacleColor = (i) => OBSTACLE_COLORS[i % OBSTACLE_COLORS.length];

/** d̂ → CSS hsl: red at d̂ ≤ 0, through yellow, to green at d̂ ≥ λ (avoidance not engaged). */
export function pseudoDistanceHue(dHat, lambda) {
  if (!Number.isFinite(dHat)) return 120;
  const t = Math.max(0, Math.min(1, dHat / Math.max(lambda, 1e-9)));
  return 120 * t;
}
