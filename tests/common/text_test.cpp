// Input text rules (docs/cli.md, "Input rules"): UTF-8 validity, a leading
// byte-order mark, and messages that echo input safely.
#include "fmpc/common/text.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "fmpc/common/error.hpp"

namespace fmpc {
namespace {

constexpr auto npos = std::string_view::npos;

TEST(Utf8, FindsTheFirstInvalidByte) {
  EXPECT_EQ(InvalidUtf8At(""), npos);
  EXPECT_EQ(InvalidUtf8At("caf\xC3\xA9 \xE2\x80\xA6 \xF0\x9F\x9A\x97"), npos);  // é … 🚗
  EXPECT_EQ(InvalidUtf8At("caf\xE9"), 3u);                                      // Latin-1 é
  EXPECT_EQ(InvalidUtf8At("ab\xC3"), 2u);                                       // cut sequence
  EXPECT_EQ(InvalidUtf8At("\xC0\xAF"), 0u);                                     // overlong '/'
  EXPECT_EQ(InvalidUtf8At("\xE0\x80\xAF"), 0u);                                 // overlong '/'
  EXPECT_EQ(InvalidUtf8At("x\xED\xA0\x80"), 1u);                                // a surrogate
  EXPECT_EQ(InvalidUtf8At("\xF4\x90\x80\x80"), 0u);                             // above U+10FFFF
  EXPECT_EQ(InvalidUtf8At("\x80"), 0u);                         // a lone continuation byte
  EXPECT_EQ(InvalidUtf8At(std::string_view("a\0b", 3)), npos);  // NUL is UTF-8 (escaped on echo)
}

TEST(Bom, OneLeadingMarkIsDropped) {
  EXPECT_EQ(WithoutBom("\xEF\xBB\xBFx,y"), "x,y");
  EXPECT_EQ(WithoutBom("x,y"), "x,y");
  EXPECT_EQ(WithoutBom("\xEF\xBB"), "\xEF\xBB");
}

TEST(EchoText, EscapesControlCharactersAndInvalidBytes) {
  EXPECT_EQ(EchoText("\x1b[31mred\x1b[0m"), "\\x1b[31mred\\x1b[0m");
  EXPECT_EQ(EchoText("a\tb\r\n\x7f"), "a\\x09b\\x0d\\x0a\\x7f");
  EXPECT_EQ(EchoText(std::string_view("a\0b", 3)), "a\\x00b");
  EXPECT_EQ(EchoText("caf\xE9"), "caf\\xe9");
  EXPECT_EQ(EchoText("\xC2\x9B"
                     "2J"),
            "\\u009b2J");                             // C1 CSI as UTF-8
  EXPECT_EQ(EchoText("caf\xC3\xA9"), "caf\xC3\xA9");  // valid text is kept
  const std::string once = EchoText("\x1b\xE9");
  EXPECT_EQ(EchoText(once), once);
}

TEST(EchoText, CutsAfterTheLimitWithAnEllipsis) {
  const std::string line(5'000'000, '7');
  const std::string echo = EchoText(line);
  EXPECT_EQ(echo, std::string(kEchoLimit, '7') + "\xE2\x80\xA6");
  EXPECT_EQ(EchoText(std::string(kEchoLimit, 'x')), std::string(kEchoLimit, 'x'));
  // Characters, not bytes: 80 é are 160 bytes and are not cut.
  std::string accents;
  for (std::size_t i = 0; i < kEchoLimit; ++i) accents += "\xC3\xA9";
  EXPECT_EQ(EchoText(accents), accents);
  EXPECT_EQ(EchoText(accents + "x"), accents + "\xE2\x80\xA6");
}

TEST(Quoted, QuotesTheEcho) {
  EXPECT_EQ(Quoted("abc"), "'abc'");
  EXPECT_EQ(Quoted("\x1b"), "'\\x1b'");
  EXPECT_EQ(Quoted(std::string(200, 'a')), "'" + std::string(kEchoLimit, 'a') + "\xE2\x80\xA6'");
}

TEST(InputError, MessagesCarryNoRawControlBytes) {
  // Whatever a thrower forgot to quote, what() is safe to print.
  const InputError e(std::string("f.yaml:1: key: expected text, got \x1b]0;pwned\x07 caf\xE9"));
  EXPECT_STREQ(e.what(), "f.yaml:1: key: expected text, got \\x1b]0;pwned\\x07 caf\\xe9");
  try {
    ThrowInputError({"t.csv", 2, "x_m"}, "a number", Quoted("\x1b[2J"));
  } catch (const InputError& thrown) {
    EXPECT_STREQ(thrown.what(), "t.csv:2: x_m: expected a number, got '\\x1b[2J'");
  }
}

// Input files are bounded (docs/reliability.md): a regular file of at most
// the limit, checked before reading.
TEST(ReadInputFile, ReadsARegularFileWithinTheLimit) {
  const std::string path = ::testing::TempDir() + "/read_input_file.txt";
  std::ofstream(path, std::ios::binary) << std::string("a\0b\n", 4);
  EXPECT_EQ(ReadInputFile(path, "test file"), std::string("a\0b\n", 4));
  EXPECT_EQ(ReadInputFile(path, "test file", 4), std::string("a\0b\n", 4));
}

void ExpectReadError(const std::string& path, std::uintmax_t limit,
                     std::initializer_list<const char*> fragments) {
  try {
    (void)ReadInputFile(path, "test file", limit);
    ADD_FAILURE() << "no InputError for " << path;
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr(path + ": expected "));
    for (const char* f : fragments) EXPECT_THAT(e.what(), ::testing::HasSubstr(f));
  }
}

TEST(ReadInputFile, RefusesMissingSpecialAndOversizedFiles) {
  ExpectReadError("/nonexistent/x.txt", kMaxInputFileBytes, {"no such file"});
  ExpectReadError("/dev/zero", kMaxInputFileBytes,
                  {"expected a regular test file", "a special file"});
  ExpectReadError(::testing::TempDir(), kMaxInputFileBytes, {"a folder"});
  const std::string path = ::testing::TempDir() + "/read_input_file_big.txt";
  std::ofstream(path, std::ios::binary) << "12345";
  ExpectReadError(path, 4, {"expected a test file of at most 4 bytes, got 5 bytes"});
  // The stated limit in MiB; the check uses the size, not the content.
  std::filesystem::resize_file(path, kMaxInputFileBytes + 1);
  ExpectReadError(path, kMaxInputFileBytes,
                  {"expected a test file of at most 64 MiB, got 67108865 bytes"});
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace fmpc
