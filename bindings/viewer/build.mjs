// Bundles the viewer (src/main.js with three.js) into one minified IIFE that a page inlines in a
// <script> element. Usage: node build.mjs [--outfile PATH]   (default dist/viewer.js)
import { build } from 'esbuild';
import { readFileSync } from 'node:fs';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';

const here = dirname(fileURLToPath(import.meta.url));
const args = process.argv.slice(2);
let outfile = join(here, 'dist', 'viewer.js');
for (let i = 0; i < args.length; ++i) {
  if (args[i] === '--outfile' && i + 1 < args.length) outfile = resolve(args[++i]);
  else {
    console.error(`build.mjs: unknown argument ${args[i]} (usage: node build.mjs [--outfile PATH])`);
    process.exit(2);
  }
}

await build({
  entryPoints: [join(here, 'src', 'main.js')],
  absWorkingDir: here,
  bundle: true,
  format: 'iife',
  minify: true,
  target: ['es2020'],
  // ASCII only, so the C++ raw-string embedding and the page need no encoding care.
  charset: 'ascii',
  // three.js's MIT notice stays in the bundle, gathered at its end.
  legalComments: 'eof',
  outfile,
  logLevel: 'warning',
});

// The bundle goes inside <script>...</script>: it must not contain anything that ends or
// re-parses the element (esbuild escapes "</script" in strings; this checks that it did).
const text = readFileSync(outfile, 'latin1');
for (const bad of ['</script', '<!--', '<script']) {
  if (text.toLowerCase().includes(bad)) {
    console.error(`build.mjs: ${outfile} contains "${bad}", which would break the inlined page`);
    process.exit(1);
  }
}
if (/[^\x00-\x7f]/.test(text)) {
  console.error(`build.mjs: ${outfile} has non-ASCII bytes`);
  process.exit(1);
}
console.log(`build.mjs: ${outfile}: ${text.length} bytes`);
