// Obstacle primitives as the planner sees them: the superquadric S used for pseudo-distances,
// meshed from its parametric form, and the true solid as line segments. All in the primitive
// frame (axis of symmetry z), metres.
//
// The implicit parameters come from the server (`Session.implicits`, or `POST /implicits` for a
// trace's scenario), computed by the Rust core (`Primitive::implicit` under the envelope in force,
// src/sim/implicit.rs): this file only draws them, it knows no envelope rule and evaluates no S.
//
//   superquadric {semi_axes h, exponents e}       S = |x/h1|^e1 + |y/h2|^e2 + |z/h3|^e3 − 1
//   cone {r_mid, slope, radial_scale k, half_height c, apex_cap}
//                 S = min((x² + y²)/(k·r(z))² + (z/c)^8, cap) − 1,   r(z) = r_mid + slope·z
//                 cap = |p − (0, 0, apex_cap.z)|² / apex_cap.radius²  (null: none)
// So a cone's surface is the union of its side (where r(z) > 0) and the cap's ball.

/** sign(x)·|x|^p: the signed power of the superellipsoid parametrisation. */
const spow = (x, p) => Math.sign(x) * Math.abs(x) ** p;

/**
 * Mesh of a server-sent implicit surface (a cone's side only; see `implicitMeshes`): positions,
 * normals (the surface's normal direction) and triangle indices.
 * Both forms use η ∈ [−π/2, π/2], ω ∈ [−π, π]; the cone's radius at each z is solved from S = 0
 * (z = c·spow(sin η, 1/4) puts the samples where the exponent-8 end caps bend).
 */
export function implicitMesh(im, nLat = 24, nLon = 40) {
  const pos = new Float32Array((nLat + 1) * (nLon + 1) * 3);
  const nor = new Float32Array(pos.length);
  let o = 0;
  for (let i = 0; i <= nLat; i++) {
    const eta = -Math.PI / 2 + (Math.PI * i) / nLat;
    const ce = Math.cos(eta), se = Math.sin(eta);
    for (let j = 0; j <= nLon; j++) {
      const w = -Math.PI + (2 * Math.PI * j) / nLon;
      const cw = Math.cos(w), sw = Math.sin(w);
      let x, y, z, gx, gy, gz;
      if (im.kind === 'superquadric') {
        const [h1, h2, h3] = im.semi_axes, [e1, e2, e3] = im.exponents;
        x = h1 * spow(ce * cw, 2 / e1);
        y = h2 * spow(ce * sw, 2 / e2);
        z = h3 * spow(se, 2 / e3);
        gx = (e1 / h1) * spow(x / h1, e1 - 1);
        gy = (e2 / h2) * spow(y / h2, e2 - 1);
        gz = (e3 / h3) * spow(z / h3, e3 - 1);
      } else {
        const { radial_scale: k, half_height: c } = im;
        z = c * spow(se, 0.25);
        const r = Math.max(0, k * (im.r_mid + im.slope * z));
        const rho = r * Math.abs(ce);
        x = rho * cw;
        y = rho * sw;
        if (r > 1e-9) {
          gx = (2 * x) / (r * r);
          gy = (2 * y) / (r * r);
          gz = ((-2 * rho * rho) / (r * r * r)) * k * im.slope + (8 / c) * (z / c) ** 7;
        } else {
          [gx, gy, gz] = [0, 0, Math.sign(z) || 1];
        }
      }
      let n = Math.hypot(gx, gy, gz);
      if (!(n > 1e-12)) {
        [gx, gy, gz] = [x, y, z];
        n = Math.hypot(x, y, z) || 1;
      }
      pos[o] = x; pos[o + 1] = y; pos[o + 2] = z;
      nor[o] = gx / n; nor[o + 1] = gy / n; nor[o + 2] = gz / n;
      o += 3;
    }
  }
  const idx = [];
  const row = nLon + 1;
  for (let i = 0; i < nLat; i++) {
    for (let j = 0; j < nLon; j++) {
      const a = i * row + j, b = a + 1, c = a + row, d = c + 1;
      idx.push(a, b, d, a, d, c);
    }
  }
  return { positions: pos, normals: nor, indices: idx };
}

/**
 * Every mesh of a server-sent implicit surface: the surface itself and, for a cone with an apex
 * cap, the cap's ball (moved to its centre on the axis).
 */
export function implicitMeshes(im) {
  const out = [implicitMesh(im)];
  const cap = im.kind === 'cone' ? im.apex_cap : null;
  if (cap) {
    const ball = implicitMesh({ kind: 'superquadric', semi_axes: [cap.radius, cap.radius, cap.radius], exponents: [2, 2, 2] });
    for (let o = 2; o < ball.positions.length; o += 3) ball.positions[o] += cap.z;
    out.push(ball);
  }
  return out;
}

/** Line segments (pairs of points, flat array) outlining the true solid of a ShapeSpec (its own geometry, no envelope). */
export function trueSolidLines(shape) {
  const out = [];
  const seg = (a, b) => out.push(...a, ...b);
  const ring = (r, z, n = 40) => {
    for (let j = 0; j < n; j++) {
      const a = (2 * Math.PI * j) / n, b = (2 * Math.PI * (j + 1)) / n;
      seg([r * Math.cos(a), r * Math.sin(a), z], [r * Math.cos(b), r * Math.sin(b), z]);
    }
  };
  // Latitude and longitude curves of a superellipsoid (the true solid of sphere, ellipsoid, superquadric).
  const sqCurves = (h, e) => {
    const p = (eta, w) => [
      h[0] * spow(Math.cos(eta) * Math.cos(w), 2 / e[0]),
      h[1] * spow(Math.cos(eta) * Math.sin(w), 2 / e[1]),
      h[2] * spow(Math.sin(eta), 2 / e[2]),
    ];
    const n = 40;
    for (let m = 0; m < 6; m++) {
      const w = (Math.PI * m) / 6;
      for (let i = 0; i < n; i++) seg(p(-Math.PI / 2 + (2 * Math.PI * i) / n, w), p(-Math.PI / 2 + (2 * Math.PI * (i + 1)) / n, w));
    }
    for (const eta of [-Math.PI / 3, -Math.PI / 6, 0, Math.PI / 6, Math.PI / 3]) {
      for (let j = 0; j < n; j++) seg(p(eta, (2 * Math.PI * j) / n), p(eta, (2 * Math.PI * (j + 1)) / n));
    }
  };
  const frustum = (rOf, z0, z1) => {
    const r0 = Math.max(0, rOf(z0)), r1 = Math.max(0, rOf(z1));
    ring(r0, z0);
    ring(r1, z1);
    for (let m = 0; m < 8; m++) {
      const a = (Math.PI * m) / 4, c = Math.cos(a), s = Math.sin(a);
      seg([r0 * c, r0 * s, z0], [r1 * c, r1 * s, z1]);
    }
  };
  switch (shape.type) {
    case 'sphere': sqCurves([shape.radius, shape.radius, shape.radius], [2, 2, 2]); break;
    case 'ellipsoid': sqCurves(shape.semi_axes, [2, 2, 2]); break;
    case 'superquadric': sqCurves(shape.semi_axes, shape.half_exponents.map((m) => 2 * m)); break;
    case 'cylinder': {
      const { radius: r, half_height: h } = shape;
      frustum(() => r, -h, h);
      ring(r, 0);
      break;
    }
    case 'cuboid': {
      const [a, b, c] = shape.half_extents;
      for (const s of [-1, 1]) {
        for (const t of [-1, 1]) {
          seg([-a, s * b, t * c], [a, s * b, t * c]);
          seg([s * a, -b, t * c], [s * a, b, t * c]);
          seg([s * a, t * b, -c], [s * a, t * b, c]);
        }
      }
      break;
    }
    case 'cone_paper':
    case 'truncated_cone': {
      const [rm, sl, c] = shape.type === 'cone_paper' ? [shape.d, 1, shape.c] : [shape.r_mid, shape.slope, shape.half_height];
      // The true frustum over |z| ≤ c, cut at the apex when it lies inside (as geometry's `frustum`).
      let z0 = -c, z1 = c;
      if (sl !== 0) {
        const apex = -rm / sl;
        if (sl > 0) z0 = Math.max(z0, apex);
        else z1 = Math.min(z1, apex);
      }
      frustum((z) => rm + sl * z, z0, z1);
      break;
    }
  }
  return new Float32Array(out);
}
