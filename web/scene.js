// The 3-D view: arm, obstacles (planner's superquadric + true solid), key points, frames, trail.
//
// Z is up: it is the base frame of the arm, and every pose of a Frame is in it. Rendering is on
// demand (a dirty flag checked once per animation frame), so many frames per second from the
// server cost one draw, and an idle view costs nothing.

import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';
import { TransformControls } from 'three/addons/controls/TransformControls.js';
import { implicitMeshes, trueSolidLines } from './shapes.js';
import { obstacleColor, pseudoDistanceHue, ALARM, UNREPORTED } from './colors.js';

/** Links of radius 0 (the paper's) are drawn at least this thick, m. */
export const MIN_LINK_VISUAL_RADIUS = 0.06;
const KEY_POINT_RADIUS = 0.07;
const TRAIL_CAPACITY = 20000;

/** A PoseSpec → [THREE.Vector3, THREE.Quaternion]; accepts all three orientation forms. */
export function poseToThree(pose) {
  const p = new THREE.Vector3(...(pose?.position ?? [0, 0, 0]));
  const q = new THREE.Quaternion();
  const o = pose?.orientation;
  if (o?.quaternion) q.set(o.quaternion.x, o.quaternion.y, o.quaternion.z, o.quaternion.w).normalize();
  // three's 'XYZ' order is R = Rx·Ry·Rz (= euler_xyz); 'ZYX' is R = Rz·Ry·Rx (= euler_zyx [z, y, x]).
  else if (o?.euler_xyz) q.setFromEuler(new THREE.Euler(o.euler_xyz[0], o.euler_xyz[1], o.euler_xyz[2], 'XYZ'));
  else if (o?.euler_zyx) q.setFromEuler(new THREE.Euler(o.euler_zyx[2], o.euler_zyx[1], o.euler_zyx[0], 'ZYX'));
  return [p, q];
}

export class Scene3D {
  constructor(container, handlers = {}) {
    this.container = container;
    this.h = handlers;
    this.dirty = true;
    this.renders = 0;
    this.fps = 0;
    this.lambda = 5;
    this.obstacles = new Map(); // id → {group, meshes, meshMat, lineMat, color, index, sig}
    this.keyPointNames = [];
    this.linkRadii = [];
    this.armScale = null;
    this.selected = null;
    this.hold = new Map(); // id → time (ms) until which server poses are ignored (the user is dragging)
    this.frame = null;

    const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
    renderer.setPixelRatio(Math.min(window.devicePixelRatio, 2));
    renderer.setClearColor(0x151a22);
    container.appendChild(renderer.domElement);
    this.renderer = renderer;

    const scene = new THREE.Scene();
    this.scene = scene;
    const camera = new THREE.PerspectiveCamera(45, 1, 0.05, 500);
    camera.up.set(0, 0, 1); // before OrbitControls: it orbits about camera.up
    camera.position.set(11, -9, 8);
    this.camera = camera;

    scene.add(new THREE.HemisphereLight(0xdde6ff, 0x30343a, 1.6));
    const sun = new THREE.DirectionalLight(0xffffff, 1.8);
    sun.position.set(5, -8, 12);
    scene.add(sun);

    const grid = new THREE.GridHelper(20, 20, 0x3a4456, 0x262d3a);
    grid.rotation.x = Math.PI / 2; // GridHelper lies in XZ; ours is the z = 0 plane
    scene.add(grid);
    const axes = new THREE.AxesHelper(1.0);
    scene.add(axes);

    this.orbit = new OrbitControls(camera, renderer.domElement);
    this.orbit.target.set(0, 0, 3);
    this.orbit.enableDamping = false;
    this.orbit.addEventListener('change', () => (this.dirty = true));

    this.gizmo = new TransformControls(camera, renderer.domElement);
    this.gizmo.setSize(0.9);
    this.gizmo.addEventListener('change', () => (this.dirty = true));
    this.gizmo.addEventListener('dragging-changed', (e) => {
      this.orbit.enabled = !e.value;
      if (this.selected) this.hold.set(this.selected, performance.now() + (e.value ? 1e9 : 600));
    });
    // The one path by which a user moves an obstacle (the numeric fields call it too).
    this.gizmo.addEventListener('objectChange', () => this.emitObstaclePose());
    scene.add(this.gizmo.getHelper());

    this.buildArm();
    this.buildMarkers();
    this.bindPicking();

    new ResizeObserver(() => this.resize()).observe(container);
    this.resize();
    this.loop = this.loop.bind(this);
    requestAnimationFrame(this.loop);
    setInterval(() => {
      this.fps = this.renders;
      this.renders = 0;
    }, 1000);
  }

  // -- building -------------------------------------------------------------------------------

  buildArm() {
    const linkMat = new THREE.MeshStandardMaterial({ color: 0xc9d2de, metalness: 0.2, roughness: 0.55 });
    const jointMat = new THREE.MeshStandardMaterial({ color: 0x7d8da3, metalness: 0.3, roughness: 0.4 });
    const cyl = new THREE.CylinderGeometry(1, 1, 1, 20, 1, true); // unit, along +Y; scaled per frame
    const ball = new THREE.SphereGeometry(1, 20, 12);
    this.arm = new THREE.Group();
    // One capsule per link segment and a ball per link point, as many as the frames bring
    // (an arm of any joint count; see ensureArmParts).
    this.armParts = { linkMat, jointMat, cyl, ball };
    this.links = [];
    this.joints = [];
    const base = new THREE.Mesh(new THREE.CylinderGeometry(0.45, 0.55, 0.2, 32), new THREE.MeshStandardMaterial({ color: 0x56627a }));
    base.rotation.x = Math.PI / 2;
    base.position.z = -0.1;
    this.arm.add(base);
    this.pedestal = base;
    this.scene.add(this.arm);
    this.arm.visible = false;

    // A free-floating base: a box at the base centre of mass (Frame.base.pose), sized from its inertia.
    this.baseBody = new THREE.Mesh(
      new THREE.BoxGeometry(1, 1, 1),
      new THREE.MeshStandardMaterial({ color: 0x8a6d3b, metalness: 0.3, roughness: 0.6, transparent: true, opacity: 0.55 }),
    );
    this.baseBody.add(new THREE.AxesHelper(0.8));
    this.baseBody.visible = false;
    this.scene.add(this.baseBody);
  }

  /**
   * Edges of the uniform box with the base's mass and (principal, CoM) inertia:
   * a² = 6·(I_yy + I_zz − I_xx)/m and likewise; the default is the shipped 2.4 × 2.4 × 3.0 m servicer.
   */
  baseBoxEdges(base) {
    const body = base?.mass_properties?.base;
    if (!body) return [2.4, 2.4, 3.0];
    const m = body.mass;
    const I = body.inertia;
    const [xx, yy, zz] = [I[0][0], I[1][1], I[2][2]];
    const edge = (v) => Math.sqrt(Math.max((6 * v) / m, 1e-4));
    return [edge(yy + zz - xx), edge(xx + zz - yy), edge(xx + yy - zz)];
  }

  buildMarkers() {
    this.eeAxes = new THREE.AxesHelper(0.8);
    this.targetAxes = new THREE.AxesHelper(0.6);
    const tgtBall = new THREE.Mesh(new THREE.SphereGeometry(0.09, 16, 8), new THREE.MeshBasicMaterial({ color: 0xffffff, transparent: true, opacity: 0.6 }));
    this.targetAxes.add(tgtBall);
    this.scene.add(this.eeAxes, this.targetAxes);

    const trailGeo = new THREE.BufferGeometry();
    this.trailPos = new Float32Array(TRAIL_CAPACITY * 3);
    trailGeo.setAttribute('position', new THREE.BufferAttribute(this.trailPos, 3).setUsage(THREE.DynamicDrawUsage));
    trailGeo.setDrawRange(0, 0);
    this.trailLen = 0;
    this.trail = new THREE.Line(trailGeo, new THREE.LineBasicMaterial({ color: 0xf4e06d }));
    this.trail.frustumCulled = false;
    this.scene.add(this.trail);

    // Active key point: a ring-like shell and a line toward the closest approach of its obstacle.
    this.activeMark = new THREE.Mesh(new THREE.SphereGeometry(KEY_POINT_RADIUS * 2.2, 16, 10), new THREE.MeshBasicMaterial({ color: 0xffffff, wireframe: true }));
    this.activeDir = new THREE.ArrowHelper(new THREE.Vector3(1, 0, 0), new THREE.Vector3(), 1, 0xffffff, 0.18, 0.1);
    this.activeMark.visible = this.activeDir.visible = false;
    this.scene.add(this.activeMark, this.activeDir);
    this.keyPoints = null;
  }

  /** Rebuild what depends on the session's configuration (obstacle shapes, radii, key points). */
  setSession(session) {
    const sc = session.scenario ?? {};
    this.floating = sc.base?.mode === 'free_floating';
    if (this.floating) {
      const [a, b, c] = this.baseBoxEdges(sc.base);
      this.baseBody.scale.set(a, b, c);
    }
    this.baseBody.visible = false;
    this.pedestal.visible = !this.floating;
    this.lambda = sc.planner?.lambda ?? 5;
    this.linkRadii = session.link_radii ?? sc.arm?.link_radii ?? [];
    this.armScale = null; // set from the first frame (updateArm)
    this.setKeyPointNames(session.key_points ?? []);
    // The server's implicit surfaces (Session.implicits); none in a trace whose scenario the
    // server could not read: then only the true solids are drawn.
    const implicits = session.implicits ?? {};
    const seen = new Set();
    (sc.obstacles ?? []).forEach((o, index) => {
      seen.add(o.id);
      const im = implicits[o.id] ?? null;
      const sig = JSON.stringify([o.primitives, im]);
      const old = this.obstacles.get(o.id);
      if (old && old.sig === sig) {
        old.index = index;
        return;
      }
      if (old) this.removeObstacle(o.id);
      this.addObstacle(o, im, index, sig);
    });
    for (const id of [...this.obstacles.keys()]) if (!seen.has(id)) this.removeObstacle(id);
    if (this.selected && !this.obstacles.has(this.selected)) this.select(null);
    if (this.frame) this.setFrame(this.frame); // redraw the last frame with the new shapes and λ
    this.dirty = true;
  }

  setKeyPointNames(names) {
    if (this.keyPoints && names.length === this.keyPointNames.length && names.every((n, i) => n === this.keyPointNames[i])) return;
    this.keyPointNames = names;
    if (this.keyPoints) {
      this.scene.remove(this.keyPoints);
      this.keyPoints.dispose();
    }
    const mesh = new THREE.InstancedMesh(new THREE.SphereGeometry(KEY_POINT_RADIUS, 12, 8), new THREE.MeshBasicMaterial(), Math.max(1, names.length));
    mesh.count = names.length;
    const white = new THREE.Color(0xffffff);
    for (let i = 0; i < names.length; i++) mesh.setColorAt(i, white);
    mesh.frustumCulled = false;
    this.keyPoints = mesh;
    this.scene.add(mesh);
  }

  /** Draws obstacle `spec`: each primitive's implicit surface from `im` (the server's), and its true solid. */
  addObstacle(spec, im, index, sig) {
    const color = new THREE.Color(obstacleColor(index));
    const group = new THREE.Group();
    group.userData.obstacleId = spec.id;
    const meshMat = new THREE.MeshStandardMaterial({ color, transparent: true, opacity: 0.42, roughness: 0.6, depthWrite: false, side: THREE.DoubleSide });
    const lineMat = new THREE.LineBasicMaterial({ color: color.clone().multiplyScalar(1.25) });
    const meshes = [];
    spec.primitives.forEach((p, j) => {
      const sub = new THREE.Group();
      const [pos, q] = poseToThree(p.offset);
      sub.position.copy(pos);
      sub.quaternion.copy(q);
      const surface = im?.primitives?.[j];
      for (const m of surface ? implicitMeshes(surface) : []) {
        const geo = new THREE.BufferGeometry();
        geo.setAttribute('position', new THREE.BufferAttribute(m.positions, 3));
        geo.setAttribute('normal', new THREE.BufferAttribute(m.normals, 3));
        geo.setIndex(m.indices);
        const mesh = new THREE.Mesh(geo, meshMat);
        mesh.userData.obstacleId = spec.id;
        mesh.userData.primitive = j;
        sub.add(mesh);
        meshes.push(mesh);
      }
      sub.add(new THREE.LineSegments(new THREE.BufferGeometry().setAttribute('position', new THREE.BufferAttribute(trueSolidLines(p.shape), 3)), lineMat));
      group.add(sub);
    });
    if (spec.pose) {
      const [pos, q] = poseToThree(spec.pose);
      group.position.copy(pos);
      group.quaternion.copy(q);
    }
    this.scene.add(group);
    this.obstacles.set(spec.id, { id: spec.id, group, meshes, meshMat, lineMat, color, index, sig, alarm: false });
  }

  /**
   * Per primitive of obstacle `id`, the extents of its drawn implicit surface in the primitive
   * frame: [[min x, min y, min z], [max x, max y, max z]] over its meshes (read by the e2e test).
   */
  drawnExtents(id) {
    const o = this.obstacles.get(id);
    if (!o) return null;
    const out = [];
    for (const m of o.meshes) {
      m.geometry.computeBoundingBox();
      const b = m.geometry.boundingBox;
      const j = m.userData.primitive;
      const prev = out[j];
      out[j] = prev ? [prev[0].map((x, k) => Math.min(x, b.min.getComponent(k))), prev[1].map((x, k) => Math.max(x, b.max.getComponent(k)))] : [b.min.toArray(), b.max.toArray()];
    }
    return out;
  }

  removeObstacle(id) {
    const o = this.obstacles.get(id);
    if (!o) return;
    if (this.selected === id) this.select(null);
    o.group.traverse((c) => c.geometry?.dispose());
    o.meshMat.dispose();
    o.lineMat.dispose();
    this.scene.remove(o.group);
    this.obstacles.delete(id);
  }

  // -- per frame ------------------------------------------------------------------------------

  setFrame(frame) {
    const first = !this.frame;
    this.frame = frame;
    const now = performance.now();
    for (const [id, pose] of Object.entries(frame.obstacles ?? {})) {
      const o = this.obstacles.get(id);
      if (!o || (this.hold.get(id) ?? 0) > now) continue;
      const [p, q] = poseToThree(pose);
      o.group.position.copy(p);
      o.group.quaternion.copy(q);
    }
    for (const o of this.obstacles.values()) {
      const c = frame.clearance?.[o.id];
      const d = frame.d_hat?.[o.id];
      const alarm = (Number.isFinite(c) && c <= 0) || (Number.isFinite(d) && d <= 0) || (frame.alarm && frame.active?.obstacle === o.id);
      if (alarm !== o.alarm) {
        o.alarm = alarm;
        o.meshMat.color.set(alarm ? ALARM : o.color);
        o.meshMat.emissive.set(alarm ? 0x550000 : 0x000000);
        o.lineMat.color.set(alarm ? ALARM : o.color.clone().multiplyScalar(1.25));
      }
    }
    this.updateArm(frame);
    this.updateKeyPoints(frame);
    if (frame.ee) this.setAxes(this.eeAxes, frame.ee);
    if (frame.target) this.setAxes(this.targetAxes, frame.target);
    this.pushTrail(frame);
    this.dirty = true;
    if (first) this.fitAll();
  }

  setAxes(obj, pose) {
    const [p, q] = poseToThree(pose);
    obj.position.copy(p);
    obj.quaternion.copy(q);
  }

  /** As many link capsules (points − 1) and joint balls (points) as the frame has link points. */
  ensureArmParts(points) {
    const { linkMat, jointMat, cyl, ball } = this.armParts;
    while (this.links.length < points - 1) {
      const m = new THREE.Mesh(cyl, linkMat);
      this.links.push(m);
      this.arm.add(m);
    }
    while (this.joints.length < points) {
      const m = new THREE.Mesh(ball, jointMat);
      this.joints.push(m);
      this.arm.add(m);
    }
  }

  updateArm(frame) {
    const lp = frame.link_points;
    if (!lp || lp.length < 2) return;
    this.ensureArmParts(lp.length);
    this.arm.visible = true;
    if (this.armScale === null) {
      // The pedestal and the pose axes follow the arm's size (the paper's reaches 8 m, a Panda 1 m).
      const reach = Math.max(...lp.map((p) => Math.hypot(p[0], p[1], p[2])));
      this.armScale = Math.min(Math.max(reach / 8, 0.05), 4);
      for (const m of [this.pedestal, this.eeAxes, this.targetAxes]) m.scale.setScalar(this.armScale);
      this.pedestal.position.z = -0.1 * this.armScale;
    }
    if (frame.base?.pose) {
      this.setAxes(this.baseBody, frame.base.pose);
      this.baseBody.visible = true;
    }
    const a = new THREE.Vector3(), b = new THREE.Vector3(), d = new THREE.Vector3();
    const up = new THREE.Vector3(0, 1, 0);
    for (let i = 0; i < this.links.length; i++) {
      const m = this.links[i];
      if (i + 1 >= lp.length) {
        m.visible = false;
        continue;
      }
      a.fromArray(lp[i]);
      b.fromArray(lp[i + 1]);
      d.subVectors(b, a);
      const len = d.length();
      const r = Math.max(this.linkRadii[i] ?? 0, MIN_LINK_VISUAL_RADIUS);
      m.visible = len > 1e-9;
      m.position.addVectors(a, b).multiplyScalar(0.5);
      if (len > 1e-9) m.quaternion.setFromUnitVectors(up, d.divideScalar(len));
      m.scale.set(r, Math.max(len, 1e-6), r);
    }
    for (let i = 0; i < this.joints.length; i++) {
      const m = this.joints[i];
      m.visible = i < lp.length;
      if (!m.visible) continue;
      m.position.fromArray(lp[i]);
      // Capsule ends: as thick as the thicker adjacent link, a little more to read as a joint.
      const r = Math.max(this.linkRadii[i - 1] ?? 0, this.linkRadii[i] ?? 0, MIN_LINK_VISUAL_RADIUS) * 1.25;
      m.scale.setScalar(r);
    }
  }

  /**
   * Key points coloured by pseudo-distance: a point that the frame names as closest to an obstacle
   * (`d_hat_point`) takes that obstacle's d̂ from the server; the server reports no d̂ for the
   * others, and the viewer evaluates no S, so they are drawn neutral grey.
   */
  updateKeyPoints(frame) {
    const kp = frame.key_points;
    if (!kp || !this.keyPoints) return;
    if (kp.length !== this.keyPoints.count) {
      // Sampling changed before the session was re-read: draw what the frame has.
      this.setKeyPointNames(kp.map((_, i) => this.keyPointNames[i] ?? `#${i}`));
    }
    const mesh = this.keyPoints;
    const fromServer = new Map();
    for (const [id, name] of Object.entries(frame.d_hat_point ?? {})) {
      const d = frame.d_hat?.[id];
      if (Number.isFinite(d)) fromServer.set(name, Math.min(d, fromServer.get(name) ?? Infinity));
    }
    const m = new THREE.Matrix4(), color = new THREE.Color();
    for (let i = 0; i < kp.length; i++) {
      m.makeTranslation(kp[i][0], kp[i][1], kp[i][2]);
      mesh.setMatrixAt(i, m);
      const d = fromServer.get(this.keyPointNames[i]);
      if (d === undefined) color.set(UNREPORTED);
      else color.setHSL(pseudoDistanceHue(d, this.lambda) / 360, 0.9, 0.55);
      mesh.setColorAt(i, color);
    }
    mesh.instanceMatrix.needsUpdate = true;
    if (mesh.instanceColor) mesh.instanceColor.needsUpdate = true;
    this.updateActive(frame);
  }

  /**
   * The active key point, and an arrow from it to the nearest vertex of the active obstacle's
   * drawn envelope (its true solid's outline when the server sent no envelope).
   */
  updateActive(frame) {
    const a = frame.active;
    const i = a ? this.keyPointNames.indexOf(a.key_point) : -1;
    const o = a ? this.obstacles.get(a.obstacle) : null;
    if (i < 0 || !o || !frame.key_points?.[i]) {
      this.activeMark.visible = this.activeDir.visible = false;
      return;
    }
    const p = new THREE.Vector3().fromArray(frame.key_points[i]);
    this.activeMark.position.copy(p);
    this.activeMark.visible = true;
    o.group.updateMatrixWorld(true);
    const drawn = o.meshes.length ? o.meshes : o.group.children.flatMap((sub) => sub.children.filter((c) => c.isLineSegments));
    const v = new THREE.Vector3(), nearest = new THREE.Vector3();
    let best = Infinity;
    for (const obj of drawn) {
      const pos = obj.geometry.getAttribute('position');
      for (let k = 0; k < pos.count; k++) {
        v.fromBufferAttribute(pos, k).applyMatrix4(obj.matrixWorld);
        const d = v.distanceToSquared(p);
        if (d < best) [best, nearest.x, nearest.y, nearest.z] = [d, v.x, v.y, v.z];
      }
    }
    best = Math.sqrt(best);
    if (!(best > 1e-9) || !Number.isFinite(best)) {
      this.activeDir.visible = false;
      return;
    }
    const dir = nearest.sub(p).divideScalar(best);
    this.activeDir.position.copy(p);
    this.activeDir.setDirection(dir);
    this.activeDir.setLength(Math.max(best, 0.05), Math.min(0.25, 0.3 * best + 0.02), Math.min(0.12, 0.15 * best + 0.01));
    this.activeDir.setColor(frame.k > 0 ? 0xff5050 : 0xffffff);
    this.activeDir.visible = true;
  }

  pushTrail(frame) {
    const p = frame.ee?.position;
    if (!p) return;
    if (this.trailLen >= TRAIL_CAPACITY) {
      // Keep the newer half: amortised O(1) per point, and the line stays one contiguous strip.
      this.trailPos.copyWithin(0, (TRAIL_CAPACITY / 2) * 3);
      this.trailLen = TRAIL_CAPACITY / 2;
    }
    this.trailPos.set(p, this.trailLen * 3);
    this.trailLen += 1;
    const geo = this.trail.geometry;
    geo.setDrawRange(0, this.trailLen);
    geo.attributes.position.needsUpdate = true;
  }

  /** Forget the last session's frame (a new one is joined): the next frame fits the view again. */
  forgetFrame() {
    this.frame = null;
    this.arm.visible = false;
    this.activeMark.visible = this.activeDir.visible = false;
    this.clearTrail();
  }

  clearTrail() {
    this.trailLen = 0;
    this.trail.geometry.setDrawRange(0, 0);
    this.dirty = true;
  }

  // -- interaction ----------------------------------------------------------------------------

  bindPicking() {
    const el = this.renderer.domElement;
    let down = null;
    el.addEventListener('pointerdown', (e) => (down = [e.clientX, e.clientY]));
    el.addEventListener('pointerup', (e) => {
      if (!down || Math.hypot(e.clientX - down[0], e.clientY - down[1]) > 4) return;
      if (this.gizmo.dragging || this.gizmo.axis) return; // a click on the gizmo is not a pick
      const r = el.getBoundingClientRect();
      const ndc = new THREE.Vector2(((e.clientX - r.left) / r.width) * 2 - 1, -((e.clientY - r.top) / r.height) * 2 + 1);
      const ray = new THREE.Raycaster();
      ray.setFromCamera(ndc, this.camera);
      const meshes = [];
      for (const o of this.obstacles.values()) o.group.traverse((c) => c.isMesh && meshes.push(c));
      const hit = ray.intersectObjects(meshes, false)[0];
      this.select(hit ? hit.object.userData.obstacleId : null);
    });
  }

  select(id) {
    this.selected = id && this.obstacles.has(id) ? id : null;
    if (this.selected) this.gizmo.attach(this.obstacles.get(this.selected).group);
    else this.gizmo.detach();
    this.dirty = true;
    this.h.onSelect?.(this.selected);
  }

  setGizmoMode(mode) {
    this.gizmo.setMode(mode);
    this.dirty = true;
  }

  /** Move the selected obstacle to a position (numeric fields): the same path as a gizmo drag. */
  setSelectedPosition(xyz) {
    const o = this.obstacles.get(this.selected);
    if (!o) return;
    o.group.position.set(...xyz);
    this.hold.set(o.id, performance.now() + 600);
    this.emitObstaclePose();
    this.dirty = true;
  }

  emitObstaclePose() {
    const o = this.obstacles.get(this.selected);
    if (!o) return;
    const p = o.group.position, q = o.group.quaternion;
    this.h.onObstaclePose?.(o.id, { position: [p.x, p.y, p.z], orientation: { quaternion: { w: q.w, x: q.x, y: q.y, z: q.z } } });
  }

  selectedPose() {
    const o = this.obstacles.get(this.selected);
    return o ? { position: o.group.position.toArray() } : null;
  }

  /** Frame the arm, the obstacles and the target, keeping the current view direction. */
  fitAll() {
    this.fits = (this.fits ?? 0) + 1; // read by the e2e test
    const box = new THREE.Box3();
    if (this.arm.visible) box.expandByObject(this.arm);
    for (const o of this.obstacles.values()) box.expandByObject(o.group);
    if (this.frame?.target) box.expandByPoint(this.targetAxes.position);
    if (box.isEmpty()) box.setFromCenterAndSize(new THREE.Vector3(0, 0, 3), new THREE.Vector3(8, 8, 8));
    const sphere = box.getBoundingSphere(new THREE.Sphere());
    // A lone point (a trace without arm or shapes: only the target) would put the camera on it.
    sphere.radius = Math.max(sphere.radius, 1);
    const fov = THREE.MathUtils.degToRad(this.camera.fov);
    const fit = Math.min(fov, 2 * Math.atan(Math.tan(fov / 2) * this.camera.aspect));
    const dist = (sphere.radius * 0.95) / Math.sin(fit / 2);
    const dir = new THREE.Vector3().subVectors(this.camera.position, this.orbit.target).normalize();
    if (!(dir.lengthSq() > 0.5)) dir.set(1, -1, 0.6).normalize(); // camera on its target, or NaN
    this.orbit.target.copy(sphere.center);
    this.camera.position.copy(sphere.center).addScaledVector(dir, dist);
    this.camera.near = Math.max(0.01, dist / 200);
    this.camera.far = dist * 20;
    this.camera.updateProjectionMatrix();
    this.orbit.update();
    this.dirty = true;
  }

  resize() {
    const w = this.container.clientWidth, h = this.container.clientHeight;
    if (!w || !h) return;
    this.renderer.setSize(w, h, false);
    this.renderer.domElement.style.width = '100%';
    this.renderer.domElement.style.height = '100%';
    this.camera.aspect = w / h;
    this.camera.updateProjectionMatrix();
    this.dirty = true;
  }

  loop() {
    requestAnimationFrame(this.loop);
    if (!this.dirty) return;
    this.dirty = false;
    const t0 = performance.now();
    this.renderer.render(this.scene, this.camera);
    this.renderMs = 0.9 * (this.renderMs ?? 0) + 0.1 * (performance.now() - t0);
    this.renders += 1;
  }
}
