// The orbit camera of `svdag render` (tools/render_camera.h), so that the
// viewer's default view is the tool's: angles in a frame of grid axes (up
// +y, front +z, right +x), the box fitted with a 4% margin, a vertical field
// of view of 30 degrees.

export type Vec3 = [number, number, number];

export interface View {
  azimuth: number; // degrees, from the front towards the right
  elevation: number; // degrees above the horizon
  fov: number; // vertical, degrees
  zoom: number; // 1: the box just fills the view
}

export const ISO_VIEW: View = { azimuth: 45, elevation: 35.26438968275466, fov: 30, zoom: 1 };

export interface Camera {
  eye: Vec3;
  forward: Vec3;
  right: Vec3;
  up: Vec3;
  halfWidth: number;
  halfHeight: number;
}

const FIT_MARGIN = 1.04;

const dot = (a: Vec3, b: Vec3): number => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];

export function setupCamera(v: View, boxMin: Vec3, boxMax: Vec3, width: number, height: number): Camera {
  const U: Vec3 = [0, 1, 0], F: Vec3 = [0, 0, 1], R: Vec3 = [1, 0, 0];
  const az = (v.azimuth * Math.PI) / 180, el = (v.elevation * Math.PI) / 180;
  const back: Vec3 = [0, 0, 0], up: Vec3 = [0, 0, 0];
  for (let a = 0; a < 3; a++) {
    const horizontal = Math.sin(az) * R[a] + Math.cos(az) * F[a];
    back[a] = Math.cos(el) * horizontal + Math.sin(el) * U[a];
    up[a] = -Math.sin(el) * horizontal + Math.cos(el) * U[a];
  }
  const right: Vec3 = [up[1] * back[2] - up[2] * back[1], up[2] * back[0] - up[0] * back[2], up[0] * back[1] - up[1] * back[0]];
  const center: Vec3 = [0, 0, 0];
  const forward: Vec3 = [-back[0], -back[1], -back[2]];
  for (let a = 0; a < 3; a++) center[a] = 0.5 * (boxMin[a] + boxMax[a]);
  const aspect = width / height;
  const zoom = v.zoom > 0 ? v.zoom : 1;
  let halfHeight = Math.tan((0.5 * v.fov * Math.PI) / 180);
  let halfWidth = halfHeight * aspect;
  let d = 0;
  for (let k = 0; k < 8; k++) {
    const p: Vec3 = [0, 0, 0];
    for (let a = 0; a < 3; a++) p[a] = ((k >> a) & 1 ? boxMax[a] : boxMin[a]) - center[a];
    const cr = dot(p, right) * FIT_MARGIN, cu = dot(p, up) * FIT_MARGIN, cf = dot(p, forward) * FIT_MARGIN;
    d = Math.max(d, Math.abs(cu) / halfHeight - cf, Math.abs(cr) / halfWidth - cf);
  }
  if (d <= 0) d = 1;
  halfHeight /= zoom;
  halfWidth /= zoom;
  const eye: Vec3 = [center[0] + back[0] * d, center[1] + back[1] * d, center[2] + back[2] * d];
  return { eye, forward, right, up, halfWidth, halfHeight };
}

/** The light of `svdag render`'s lambert shading: near the eye, above and
 * left of it (camera axes back 1, up 0.55, right -0.35), normalized. */
export function lightDirection(c: Camera): Vec3 {
  const l: Vec3 = [0, 0, 0];
  for (let a = 0; a < 3; a++) l[a] = -c.forward[a] + 0.55 * c.up[a] - 0.35 * c.right[a];
  const n = Math.hypot(l[0], l[1], l[2]);
  return [l[0] / n, l[1] / n, l[2] / n];
}
