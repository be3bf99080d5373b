// A thin RAII layer over SQLite: a connection and prepared statements with
// typed binds and columns. Every error throws std::runtime_error with
// SQLite's message and the statement.
#pragma once

#include <sqlite3.h>

#include <cstdint>
#include <string>

namespace scheduler {

class Statement {
 public:
  Statement(sqlite3* db, const std::string& sql);
  ~Statement();
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;
  Statement(Statement&& o) noexcept;

  // Binds by position, from 1.
  Statement& bind(int i, int64_t v);
  Statement& bind(int i, int v) { return bind(i, int64_t(v)); }
  Statement& bind(int i, double v);
  Statement& bind(int i, const std::string& v);

  bool step();  // true: a row is ready
  void run();   // steps to the end (for statements without rows)
  void reset();

  int64_t integer(int column) const;
  double real(int column) const;
  std::string text(int column) const;

 private:
  sqlite3* db_;
  sqlite3_stmt* stmt_ = nullptr;
  std::string sql_;
};

class Database {
 public:
  // Opens (creating) the file; WAL journal, foreign keys on, a busy timeout.
  explicit Database(const std::string& path);
  ~Database();
  Database(const Database&) = delete;
  Database& operator=(const Database&) = delete;

  void exec(const std::string& sql);
  Statement prepare(const std::string& sql) { return Statement(db_, sql); }
  int64_t lastInsertId() const;
  int changes() const;
  sqlite3* handle() const { return db_; }

 private:
  friend class Transaction;
  sqlite3* db_ = nullptr;
  int depth_ = 0;  // open Transactions
};

// BEGIN IMMEDIATE ... COMMIT, rolled back when destroyed without commit().
// Inside another one it is a savepoint: its changes are committed (or rolled
// back) with the outer one, so several steps of one decision cost one commit.
class Transaction {
 public:
  explicit Transaction(Database& db);
  ~Transaction();
  void commit();

 private:
  Database& db_;
  int level_ = 0;  // 1: the outermost
  bool done_ = false;
};

}  // namespace scheduler
