// Vite builds the dashboard into dist/ (served by `pdr serve`); Vitest runs the unit tests
// of the pure modules (src/**/*.test.ts) in Node, without a browser.
import { resolve } from "node:path";
import { defineConfig } from "vitest/config";

const backend = process.env.PDR_BACKEND ?? "http://127.0.0.1:8000";

export default defineConfig({
  base: "./",
  build: {
    outDir: "dist",
    emptyOutDir: true,
    sourcemap: true,
    target: "es2022",
    rollupOptions: {
      input: { main: resolve(import.meta.dirname, "index.html"), bench: resolve(import.meta.dirname, "bench.html") },
    },
  },
  server: {
    proxy: { "/api": backend, "/ws": { target: backend.replace(/^http/, "ws"), ws: true } },
  },
  test: { include: ["src/**/*.test.ts", "scripts/**/*.test.ts"], environment: "node" },
});
