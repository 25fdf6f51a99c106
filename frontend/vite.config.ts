import { defineConfig } from "vite";
import react from "@vitejs/plugin-react";

// The backend serves dist/ at /; in `npm run dev` the API is proxied to a local backend.
const backend = process.env.THROTTLELAB_BACKEND ?? "http://127.0.0.1:8000";

export default defineConfig({
  plugins: [react()],
  build: { outDir: "dist", chunkSizeWarningLimit: 1000 },
  server: {
    proxy: {
      "/api": backend,
      "/openapi.json": backend,
      "/ws": { target: backend.replace(/^http/, "ws"), ws: true },
    },
  },
  test: { environment: "node", include: ["src/**/*.test.ts", "src/**/*.test.tsx"] },
});
