// Tokenises a .mission file with VS Code's own TextMate engine
// (vscode-textmate + vscode-oniguruma) and checks the scopes of a few tokens.
// Usage: npm install vscode-textmate@9 vscode-oniguruma@2 && node test/grammar.js FILE
const fs = require("fs");
const path = require("path");
const tm = require("vscode-textmate");
const oniguruma = require("vscode-oniguruma");

const wasm = fs.readFileSync(require.resolve("vscode-oniguruma/release/onig.wasm")).buffer;
const onig = oniguruma.loadWASM(wasm).then(() => ({
  createOnigScanner: (p) => new oniguruma.OnigScanner(p),
  createOnigString: (s) => new oniguruma.OnigString(s),
}));
const registry = new tm.Registry({
  onigLib: onig,
  loadGrammar: async () =>
    tm.parseRawGrammar(
      fs.readFileSync(path.join(__dirname, "../syntaxes/mission.tmLanguage.json"), "utf8"),
      "mission.tmLanguage.json"
    ),
});

(async () => {
  const grammar = await registry.loadGrammar("source.mission");
  const text = fs.readFileSync(process.argv[2], "utf8");
  const seen = new Map();
  let rule = tm.INITIAL;
  for (const line of text.split("\n")) {
    const r = grammar.tokenizeLine(line, rule);
    for (const t of r.tokens) {
      const word = line.slice(t.startIndex, t.endIndex).trim();
      if (word && !seen.has(word)) seen.set(word, t.scopes[t.scopes.length - 1]);
    }
    rule = r.ruleStack;
  }
  const expect = {
    "□": "keyword.operator.temporal.mission",
    "◇": "keyword.operator.temporal.mission",
    "// The case study of Ahlberg & Dimarogonas (CASE 2019), §VIII.": "comment.line.double-slash.mission",
    "¬": "keyword.operator.logical.mission",
    "∧": "keyword.operator.logical.mission",
    "≤": "keyword.operator.comparison.mission",
    region: "keyword.other.item.mission",
    r1: "entity.name.type.mission",
    box: "keyword.other.mission",
    "0.25": "constant.numeric.mission",
    hard: "keyword.other.specification.mission",
    u_max: "variable.other.property.mission",
  };
  let failed = 0;
  for (const [word, scope] of Object.entries(expect)) {
    const got = seen.get(word);
    const ok = got === scope;
    if (!ok) failed++;
    console.log(`${ok ? "ok  " : "FAIL"} ${word.slice(0, 12).padEnd(12)} ${got}`);
  }
  process.exit(failed ? 1 : 0);
})();
