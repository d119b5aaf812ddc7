# tests for output/
