import { describe, expect, it } from "vitest";
import { applyFit, asSettings, fitCaruso, fitEllipse, fitWarnings, parseMagCsv, solve, sqrt2x2 } from "./fit";

// a level turn through 360° in a 40 µT horizontal field, stretched (soft iron) and shifted (hard iron)
function turn(n = 360, hard: [number, number] = [12, -7], sx = 1.3, sy = 0.8, rot = 0.3) {
  const x: number[] = [];
  const y: number[] = [];
  for (let i = 0; i < n; i++) {
    const a = (2 * Math.PI * i) / n;
    const u = 40 * sx * Math.cos(a);
    const v = 40 * sy * Math.sin(a);
    x.push(hard[0] + Math.cos(rot) * u - Math.sin(rot) * v);
    y.push(hard[1] + Math.sin(rot) * u + Math.cos(rot) * v);
  }
  return { x, y };
}

describe("compass fits", () => {
  it("the ellipse fit finds the hard iron and maps the samples onto a circle", () => {
    const { x, y } = turn();
    const fit = fitEllipse(x, y);
    expect(fit.hard[0]).toBeCloseTo(12, 6);
    expect(fit.hard[1]).toBeCloseTo(-7, 6);
    const cal = applyFit(fit, x, y);
    for (let i = 0; i < x.length; i++) expect(Math.hypot(cal.x[i]!, cal.y[i]!)).toBeCloseTo(fit.radius, 6);
    expect(fit.radius).toBeCloseTo(40 * Math.sqrt(1.3 * 0.8), 6);
  });
  it("Caruso's method is exact for an axis-aligned ellipse", () => {
    const { x, y } = turn(720, [5, 3], 1.5, 1, 0);
    const fit = fitCaruso(x, y);
    expect(fit.hard[0]).toBeCloseTo(5, 6);
    expect(fit.hard[1]).toBeCloseTo(3, 6);
    const cal = applyFit(fit, x, y);
    expect(Math.hypot(cal.x[0]!, cal.y[0]!)).toBeCloseTo(Math.hypot(cal.x[180]!, cal.y[180]!), 6);
  });
  it("refuses too few samples and a device that did not turn", () => {
    expect(() => fitEllipse([1, 2], [1, 2])).toThrow(/at least 10/);
    expect(() => fitCaruso(new Array(20).fill(1), new Array(20).fill(2))).toThrow(/did not turn/);
  });
  it("linear algebra helpers", () => {
    expect(solve([[2, 1], [1, 3]], [3, 5]).map((v) => +v.toFixed(12))).toEqual([0.8, 1.4]);
    const [a, b, c, d] = sqrt2x2(5, 2, 2);
    expect(a * a + b * c).toBeCloseTo(5, 12);
    expect(a * b + b * d).toBeCloseTo(2, 12);
    expect(c * b + d * d).toBeCloseTo(2, 12);
  });
  it("reads the magnetometer columns of a pdr-csv file", () => {
    const m = parseMagCsv("# mounting: flu\nt_s,acc_x,acc_y,acc_z,mag_x,mag_y,mag_z\n0,0,0,9.8,1,2,3\n0.02,0,0,9.8,4,5,6\n");
    expect(m).toEqual({ x: [1, 4], y: [2, 5], z: [3, 6] });
    expect(() => parseMagCsv("t_s,acc_x\n0,1\n")).toThrow(/mag_x/);
  });
  it("gives a settings compass part", () => {
    expect(asSettings({ method: "caruso", hard: [1, 2], soft: [1, 0, 0, 2], radius: 40 })).toEqual({ hard_iron_uT: [1, 2, 0], soft_iron: [[1, 0, 0], [0, 2, 0], [0, 0, 1]] });
  });
});

describe("3-D ellipsoid fit", () => {
  it("finds hard and soft iron of samples over a whole sphere", async () => {
    const { fitEllipsoid, applyFit3, eigSym3 } = await import("./fit");
    const x: number[] = [], y: number[] = [], z: number[] = [];
    const A = [[1.2, 0.1, 0], [0.1, 0.9, 0.05], [0, 0.05, 1.1]];
    for (let i = 0; i < 40; i++) for (let j = 0; j < 20; j++) {
      const th = (2 * Math.PI * i) / 40, ph = Math.PI * (j + 0.5) / 20;
      const u = [50 * Math.sin(ph) * Math.cos(th), 50 * Math.sin(ph) * Math.sin(th), 50 * Math.cos(ph)];
      x.push(10 + A[0]![0]! * u[0]! + A[0]![1]! * u[1]! + A[0]![2]! * u[2]!);
      y.push(-20 + A[1]![0]! * u[0]! + A[1]![1]! * u[1]! + A[1]![2]! * u[2]!);
      z.push(5 + A[2]![0]! * u[0]! + A[2]![1]! * u[1]! + A[2]![2]! * u[2]!);
    }
    const fit = fitEllipsoid(x, y, z);
    expect(fit.hard[0]).toBeCloseTo(10, 6);
    expect(fit.hard[1]).toBeCloseTo(-20, 6);
    expect(fit.hard[2]).toBeCloseTo(5, 6);
    const cal = applyFit3(fit, { x, y, z });
    const r = cal.x.map((v, i) => Math.hypot(v, cal.y[i]!, cal.z[i]!));
    for (const v of r) expect(v).toBeCloseTo(fit.radius, 6);
    const e = eigSym3([[2, 1, 0], [1, 2, 0], [0, 0, 5]]);
    expect([...e.values].sort((a, b) => a - b).map((v) => +v.toFixed(10))).toEqual([1, 3, 5]);
  });
  it("reads an iNEMO GUI log in mGauss as µT", () => {
    const m = parseMagCsv("Time[ms],AccX[mg],AccY[mg],AccZ[mg],GyroX[dps],GyroY[dps],GyroZ[dps],MagX[mGauss],MagY[mGauss],MagZ[mGauss]\n1,22,-9,1023,2,0,2,47,134,-376\n");
    expect(m.x[0]).toBeCloseTo(4.7);
    expect(m.y[0]).toBeCloseTo(13.4);
    expect(m.z[0]).toBeCloseTo(-37.6);
  });
});

describe("fit warnings", () => {
  const circle = (r: number, degrees: number) => {
    const a = Array.from({ length: 200 }, (_, i) => ((i / 199) * degrees * Math.PI) / 180);
    return { x: a.map((t) => r * Math.cos(t)), y: a.map((t) => r * Math.sin(t)), z: a.map(() => 0) };
  };
  // field directions over the whole sphere (a Fibonacci lattice) of radius r, scaled by 1 + wobble·sin(7i)
  const sphere = (r: number, wobble = 0) => {
    const n = 400;
    const p = Array.from({ length: n }, (_, i) => {
      const z = 1 - (2 * (i + 0.5)) / n;
      const t = i * Math.PI * (3 - Math.sqrt(5));
      const s = r * (1 + wobble * Math.sin(7 * i));
      return [s * Math.sqrt(1 - z * z) * Math.cos(t), s * Math.sqrt(1 - z * z) * Math.sin(t), s * z];
    });
    return { x: p.map((v) => v[0]!), y: p.map((v) => v[1]!), z: p.map((v) => v[2]!) };
  };
  it("a full turn in the Earth's field is fine", () => {
    expect(fitWarnings("ellipse", 20, circle(20, 360))).toEqual([]);
  });
  it("a straight walk's few µT or a part of the circle is said", () => {
    expect(fitWarnings("ellipsoid", 2.3, circle(2.3, 360))[0]).toMatch(/2\.3 µT, not the Earth's/);
    expect(fitWarnings("caruso", 20, circle(20, 90))[0]).toMatch(/cover 100° of the circle/);
  });
  it("an ellipsoid over a changing field, or from a level turn only, is said", () => {
    expect(fitWarnings("ellipsoid", 48, sphere(48))).toEqual([]);
    expect(fitWarnings("ellipsoid", 48, sphere(48, 0.15))[0]).toMatch(/magnitude varies by 10\.\d %/);
    const level = fitWarnings("ellipsoid", 40, circle(40, 360));
    expect(level).toHaveLength(1);
    expect(level[0]).toMatch(/not turned through enough orientations/);
  });
});
