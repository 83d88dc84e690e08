/* ---- kaxan-build patch "fmu-state" (runner/build/csrc/fmi2/state.c) ---------------------
   An FMU state is a copy of the ModelInstance, which is plain data (numbers, flags, fixed
   arrays; the patch checks that the model has no String variables, whose owned texts would
   need more), in a KxSavedState tagged with KX_SAVED_MAGIC so that a handle which is not one
   of ours is refused with a message instead of being copied from. Restoring takes the saved
   lifecycle state too (as the Modelica Association's Reference FMUs do, and fmusim relies on:
   it restores a serialized state right after fmi2Instantiate and steps on); what stays the
   instance's own: the callbacks, the interface type and KxEnvironment (name, logging). So a
   field added to ModelInstance later is saved and restored without touching this file.
   The serialized form is a KxStateHeader (magic, format, GUID, size of the instance) followed by
   the instance's bytes with the callbacks and the environment zeroed. */
#define KX_SAVED_MAGIC 0x4B58535441544531ULL   /* "KXSTATE1": never a valid user-space pointer */

typedef struct {
    uint64_t magic;
    ModelInstance instance;
} KxSavedState;

static KxSavedState* kx_saved(const void* handle) {
    const KxSavedState* saved = handle;
    return saved && saved->magic == KX_SAVED_MAGIC ? (KxSavedState*)saved : NULL;
}

/* Copy a saved instance into dst, keeping dst's callbacks, interface type and environment. */
static void kx_copy_state(ModelInstance* dst, const ModelInstance* src) {
    const fmi2CallbackFunctions callbacks = dst->callbacks;
    const fmi2Type type = dst->type;
    const KxEnvironment environment = dst->kx;
    memmove(dst, src, sizeof(ModelInstance));
    dst->callbacks = callbacks; dst->type = type; dst->kx = environment;
}

#define KX_STATE_MAGIC "KAXAN-FMU-STATE"
#define KX_STATE_FORMAT 1u

typedef struct {
    char magic[16];
    char guid[48];
    uint32_t format;
    uint32_t fmi_major;
    uint64_t instance_size;
} KxStateHeader;

FMI_EXPORT fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate* FMUstate) {
    ModelInstance* m = c;
    if (!m) return fmi2Error;
    if (!FMUstate) { kx_log(m, fmi2Error, "error", "fmi2GetFMUstate: NULL FMUstate pointer"); return fmi2Error; }
    KxSavedState* saved = kx_saved(*FMUstate);
    if (*FMUstate && !saved) { kx_log(m, fmi2Error, "error", "fmi2GetFMUstate: *FMUstate is neither NULL nor an FMU state of this FMU"); return fmi2Error; }
    if (!saved) {
        saved = m->callbacks.allocateMemory(1, sizeof(KxSavedState));
        if (!saved) { kx_log(m, fmi2Error, "error", "fmi2GetFMUstate: out of memory (%lu bytes)", (unsigned long)sizeof(KxSavedState)); return fmi2Error; }
        saved->magic = KX_SAVED_MAGIC;
    }
    memcpy(&saved->instance, m, sizeof(ModelInstance));
    *FMUstate = saved;
    return fmi2OK;
}

FMI_EXPORT fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate) {
    ModelInstance* m = c;
    if (!m) return fmi2Error;
    const KxSavedState* saved = kx_saved(FMUstate);
    if (!saved) { kx_log(m, fmi2Error, "error", "fmi2SetFMUstate: %s", FMUstate ? "not an FMU state of this FMU" : "NULL FMUstate"); return fmi2Error; }
    if (saved->instance.type != m->type) {
        kx_log(m, fmi2Error, "error", "fmi2SetFMUstate: the state was saved by a %s instance, this one is %s",
               saved->instance.type == fmi2CoSimulation ? "Co-Simulation" : "Model Exchange",
               m->type == fmi2CoSimulation ? "Co-Simulation" : "Model Exchange");
        return fmi2Error;
    }
    kx_copy_state(m, &saved->instance);
    return fmi2OK;
}

FMI_EXPORT fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate* FMUstate) {
    ModelInstance* m = c;
    if (!m) return fmi2Error;
    if (!FMUstate) { kx_log(m, fmi2Error, "error", "fmi2FreeFMUstate: NULL FMUstate pointer"); return fmi2Error; }
    KxSavedState* direct = kx_saved(FMUstate);
    if (direct) {   /* given the state instead of a pointer to it (fmusim 0.0.39 does this) */
        kx_log(m, fmi2Warning, "error", "fmi2FreeFMUstate was given the FMU state itself instead of a pointer to it; freed it");
        direct->magic = 0;
        m->callbacks.freeMemory(direct);
        return fmi2OK;
    }
    if (!*FMUstate) return fmi2OK;
    KxSavedState* saved = kx_saved(*FMUstate);
    if (!saved) { kx_log(m, fmi2Error, "error", "fmi2FreeFMUstate: *FMUstate is not an FMU state of this FMU"); return fmi2Error; }
    saved->magic = 0;
    m->callbacks.freeMemory(saved);
    *FMUstate = NULL;
    return fmi2OK;
}

#define KX_STATE_SIZE (sizeof(KxStateHeader) + sizeof(ModelInstance))

FMI_EXPORT fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t* size) {
    ModelInstance* m = c;
    if (!m) return fmi2Error;
    if (!kx_saved(FMUstate) || !size) { kx_log(m, fmi2Error, "error", "fmi2SerializedFMUstateSize: %s", size ? "not an FMU state of this FMU" : "NULL size"); return fmi2Error; }
    *size = KX_STATE_SIZE;
    return fmi2OK;
}

FMI_EXPORT fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate, fmi2Byte serializedState[], size_t size) {
    ModelInstance* m = c;
    if (!m) return fmi2Error;
    const KxSavedState* saved = kx_saved(FMUstate);
    if (!saved || !serializedState) { kx_log(m, fmi2Error, "error", "fmi2SerializeFMUstate: %s", saved ? "NULL buffer" : "not an FMU state of this FMU"); return fmi2Error; }
    if (size != KX_STATE_SIZE) {
        kx_log(m, fmi2Error, "error", "fmi2SerializeFMUstate: buffer of %lu bytes, the state needs %lu (fmi2SerializedFMUstateSize)",
               (unsigned long)size, (unsigned long)KX_STATE_SIZE);
        return fmi2Error;
    }
    KxStateHeader header;
    memset(&header, 0, sizeof header);
    memcpy(header.magic, KX_STATE_MAGIC, sizeof KX_STATE_MAGIC);
    snprintf(header.guid, sizeof header.guid, "%s", KX_GUID);
    header.format = KX_STATE_FORMAT; header.fmi_major = 2; header.instance_size = sizeof(ModelInstance);
    fmi2Byte* body = serializedState + sizeof header;   /* not necessarily aligned: bytes only */
    memcpy(serializedState, &header, sizeof header);
    memcpy(body, &saved->instance, sizeof(ModelInstance));
    memset(body + offsetof(ModelInstance, callbacks), 0, sizeof(fmi2CallbackFunctions));
    memset(body + offsetof(ModelInstance, kx), 0, sizeof(KxEnvironment));
    return fmi2OK;
}

FMI_EXPORT fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size, fmi2FMUstate* FMUstate) {
    ModelInstance* m = c;
    if (!m) return fmi2Error;
    if (!serializedState || !FMUstate) { kx_log(m, fmi2Error, "error", "fmi2DeSerializeFMUstate: NULL buffer or FMUstate pointer"); return fmi2Error; }
    KxStateHeader header;
    if (size < sizeof header) { kx_log(m, fmi2Error, "error", "fmi2DeSerializeFMUstate: %lu bytes are not a serialized state of this FMU", (unsigned long)size); return fmi2Error; }
    memcpy(&header, serializedState, sizeof header);
    if (memcmp(header.magic, KX_STATE_MAGIC, sizeof KX_STATE_MAGIC) != 0 || header.format != KX_STATE_FORMAT || header.fmi_major != 2) {
        kx_log(m, fmi2Error, "error", "fmi2DeSerializeFMUstate: not a serialized FMI 2.0 state of a kaxan-build FMU (format %u)", (unsigned)KX_STATE_FORMAT);
        return fmi2Error;
    }
    header.guid[sizeof header.guid - 1] = '\0';
    if (strcmp(header.guid, KX_GUID) != 0) {
        kx_log(m, fmi2Error, "error", "fmi2DeSerializeFMUstate: the state was saved by another FMU (GUID %s, this FMU %s)", header.guid, KX_GUID);
        return fmi2Error;
    }
    if (header.instance_size != sizeof(ModelInstance) || size != KX_STATE_SIZE) {
        kx_log(m, fmi2Error, "error", "fmi2DeSerializeFMUstate: %lu bytes for an instance of %lu, this binary needs %lu",
               (unsigned long)size, (unsigned long)header.instance_size, (unsigned long)sizeof(ModelInstance));
        return fmi2Error;
    }
    KxSavedState* state = kx_saved(*FMUstate);
    if (*FMUstate && !state) { kx_log(m, fmi2Error, "error", "fmi2DeSerializeFMUstate: *FMUstate is neither NULL nor an FMU state of this FMU"); return fmi2Error; }
    if (!state) {
        state = m->callbacks.allocateMemory(1, sizeof(KxSavedState));
        if (!state) { kx_log(m, fmi2Error, "error", "fmi2DeSerializeFMUstate: out of memory"); return fmi2Error; }
        state->magic = KX_SAVED_MAGIC;
    }
    memcpy(&state->instance, serializedState + sizeof header, sizeof(ModelInstance));
    state->instance.callbacks = m->callbacks; state->instance.kx = m->kx;
    *FMUstate = state;
    return fmi2OK;
}
