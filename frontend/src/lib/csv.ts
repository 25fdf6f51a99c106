/** Parse a numeric CSV (header row of names, then numbers; empty or "nan" is NaN). */
export function parseNumericCsv(text: string): Record<string, Float64Array> {
  const lines = text.split(/\r?\n/).filter((l) => l.length > 0);
  if (lines.length === 0) throw new Error("empty CSV");
  const names = lines[0].split(",").map((s) => s.trim());
  const cols = names.map(() => new Float64Array(lines.length - 1));
  for (let r = 1; r < lines.length; r++) {
    const cells = lines[r].split(",");
    if (cells.length !== names.length) {
      throw new Error(`CSV row ${r + 1} has ${cells.length} cells, the header has ${names.length}`);
    }
    for (let c = 0; c < names.length; c++) {
      const t = cells[c].trim();
      cols[c][r - 1] = t === "" || t.toLowerCase() === "nan" ? NaN : Number(t);
    }
  }
  return Object.fromEntries(names.map((n, i) => [n, cols[i]]));
}
