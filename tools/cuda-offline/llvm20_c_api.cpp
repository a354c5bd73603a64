// The eight LLVM C API functions that cubecl-llvm 0.11 (through llvm-sys 231) calls and that
// LLVM 19 does not export yet (they appeared in LLVM 20-21 as thin wrappers of C++ API that
// LLVM 19 already has). Compiled against Debian's LLVM 19 by llvm-standin.sh, so that a machine
// which cannot download the tracel-llvm 23 bundle can still link `--features cuda`.
//
// Each body is the upstream wrapper's, written with LLVM 19's C++ API: build the instruction with
// the C API LLVM 19 has, then set its synchronisation scope.

#include <llvm-c/Core.h>
#include <llvm-c/IRReader.h>
#include <llvm-c/Orc.h>
#include <llvm/ExecutionEngine/Orc/ThreadSafeModule.h>
#include <llvm/IR/Instructions.h>
#include <llvm/IR/LLVMContext.h>
#include <llvm/IR/Module.h>
#include <llvm/IRReader/IRReader.h>
#include <llvm/Support/MemoryBuffer.h>
#include <llvm/Support/SourceMgr.h>
#include <llvm/Support/raw_ostream.h>

#include <cstring>
#include <memory>
#include <string>

using namespace llvm;

namespace {
void set_scope(Value *v, unsigned ssid) {
  auto *inst = cast<Instruction>(v);
  if (auto *i = dyn_cast<LoadInst>(inst)) return i->setSyncScopeID(ssid);
  if (auto *i = dyn_cast<StoreInst>(inst)) return i->setSyncScopeID(ssid);
  if (auto *i = dyn_cast<FenceInst>(inst)) return i->setSyncScopeID(ssid);
  if (auto *i = dyn_cast<AtomicCmpXchgInst>(inst)) return i->setSyncScopeID(ssid);
  if (auto *i = dyn_cast<AtomicRMWInst>(inst)) return i->setSyncScopeID(ssid);
}
}  // namespace

extern "C" {

unsigned LLVMGetSyncScopeID(LLVMContextRef C, const char *Name, size_t SLen) {
  return unwrap(C)->getOrInsertSyncScopeID(StringRef(Name, SLen));
}

LLVMBool LLVMIsAtomic(LLVMValueRef Inst) {
  auto *i = dyn_cast<Instruction>(unwrap(Inst));
  return i != nullptr && i->isAtomic();
}

void LLVMSetAtomicSyncScopeID(LLVMValueRef AtomicInst, unsigned SSID) {
  set_scope(unwrap(AtomicInst), SSID);
}

LLVMValueRef LLVMBuildFenceSyncScope(LLVMBuilderRef B, LLVMAtomicOrdering Ordering,
                                     unsigned SSID, const char *Name) {
  LLVMValueRef fence = LLVMBuildFence(B, Ordering, 0, Name);
  set_scope(unwrap(fence), SSID);
  return fence;
}

LLVMValueRef LLVMBuildAtomicRMWSyncScope(LLVMBuilderRef B, LLVMAtomicRMWBinOp Op,
                                         LLVMValueRef Ptr, LLVMValueRef Val,
                                         LLVMAtomicOrdering Ordering, unsigned SSID) {
  LLVMValueRef rmw = LLVMBuildAtomicRMW(B, Op, Ptr, Val, Ordering, 0);
  set_scope(unwrap(rmw), SSID);
  return rmw;
}

LLVMValueRef LLVMBuildAtomicCmpXchgSyncScope(LLVMBuilderRef B, LLVMValueRef Ptr,
                                             LLVMValueRef Cmp, LLVMValueRef New,
                                             LLVMAtomicOrdering SuccessOrdering,
                                             LLVMAtomicOrdering FailureOrdering,
                                             unsigned SSID) {
  LLVMValueRef cx = LLVMBuildAtomicCmpXchg(B, Ptr, Cmp, New, SuccessOrdering, FailureOrdering, 0);
  set_scope(unwrap(cx), SSID);
  return cx;
}

// As LLVMParseIRInContext, but the caller keeps the memory buffer (LLVM 21's contract).
LLVMBool LLVMParseIRInContext2(LLVMContextRef ContextRef, LLVMMemoryBufferRef MemBuf,
                               LLVMModuleRef *OutM, char **OutMessage) {
  SMDiagnostic diag;
  std::unique_ptr<Module> module =
      parseIR(unwrap(MemBuf)->getMemBufferRef(), diag, *unwrap(ContextRef));
  *OutM = wrap(module.release());
  if (*OutM == nullptr) {
    if (OutMessage != nullptr) {
      std::string text;
      raw_string_ostream os(text);
      diag.print(nullptr, os, false);
      *OutMessage = strdup(os.str().c_str());
    }
    return 1;
  }
  return 0;
}

// LLVM 21's: a thread-safe context that takes ownership of an existing LLVMContext.
LLVMOrcThreadSafeContextRef LLVMOrcCreateNewThreadSafeContextFromLLVMContext(LLVMContextRef Ctx) {
  auto *context = new orc::ThreadSafeContext(std::unique_ptr<LLVMContext>(unwrap(Ctx)));
  return reinterpret_cast<LLVMOrcThreadSafeContextRef>(context);
}

}  // extern "C"
