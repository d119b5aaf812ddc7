# tests for mesher/
