Content-Length: 14

[1, 2, garbageContent-Length: 511

{"jsonrpc": "2.0", "method": "textDocument/didOpen", "params": {"textDocument": {"uri": "file:///f.mission", "languageId": "mission", "version": 1, "text": "region home = box [0, 0] .. [1, 1];\nregion hall = box [1, 0] .. [2, 1] label wet;\nregion lab  = box [2, 0] .. [3, 1] label goal;\nregion pit  = box [1, 1] .. [2, 2];\ndynamics drone { A = [[0, 0], [0, 0]]; B = [[1, 0], [0, 1]]; u_max = 20.0; gain = 4; }\nagent scout {\n  dynamics drone; start home;\n  hard: G !pit;\n  soft: F[8e4, 8e4] goal;\n}\n"}}}Content-Length: 158

{"jsonrpc": "2.0", "id": 7, "method": "textDocument/hover", "params": {"textDocument": {"uri": "file:///f.mission"}, "position": {"line": 8, "character": 9}}}Content-Length: 514

{"jsonrpc": "2.0", "method": "textDocument/didChange", "params": {"textDocument": {"uri": "file:///f.mission", "version": 2}, "contentChanges": [{"text": "region home = box [0, 0] .. [1, 1];\nregion hall = box [1, 0] .. [2, 1] label wet;\nregion lab  = box [2, 0] .. [3, 1] label goal;\nregion pit  = box [1, 1] .. [2, 2];\ndynamics drone { A = [[0, 0], [0, 0]]; B = [[1, 0], [0, 1]]; u_max = 20.0; gain = 4; }\nagent scout {\n  dynamics drone; start home;\n  hard: G !pit;\n  soft: F[1e300, 1e300] goal;\n}\n"}]}}Content-Length: 126

{"jsonrpc": "2.0", "id": 8, "method": "textDocument/documentSymbol", "params": {"textDocument": {"uri": "file:///f.mission"}}}