/* ---- kaxan-build patch "fmu-state" (runner/build/csrc/fmi3/state.c) ---------------------
   An FMU state is a copy of the ModelInstance, which is plain data (numbers, flags, fixed
   arrays; the patch checks that the model has no String variables, whose owned texts would
   need more), in a KxSavedState tagged with KX_SAVED_MAGIC so that a handle which is not one
   of ours is refused with a message instead of being copied from. Restoring takes the saved
   lifecycle state too (as the Modelica Association's Reference FMUs do, and fmusim relies on:
   it restores a serialized state right after fmi3InstantiateCoSimulation and steps on); what stays the
   instance's own: the logger and its environment, the interface type and KxEnvironment. So a
   field added to ModelInstance later is saved and restored without touching this file.
   The serialized form is a KxStateHeader (magic, format, GUID, size of the instance) followed by
   the instance's bytes with the logger and the environment zeroed. */
#define KX_SAVED_MAGIC 0x4B58535441544531ULL   /* "KXSTATE1": never a valid user-space pointer */

typedef struct {
    uint64_t magic;
    ModelInstance instance;
} KxSavedState;

static KxSavedState* kx_saved(const void* handle) {
    const KxSavedState* saved = handle;
    return saved && saved->magic == KX_SAVED_MAGIC ? (KxSavedState*)saved : NULL;
}

/* Copy a saved instance into dst, keeping dst's logger, interface type and environment. */
static void kx_copy_state(ModelInstance* dst, const ModelInstance* src) {
    const fmi3InstanceEnvironment environment = dst->environment;
    const fmi3LogMessageCallback logger = dst->logger;
    const enum InterfaceType type = dst->type;
    const KxEnvironment kx = dst->kx;
    memmove(dst, src, sizeof(ModelInstance));
    dst->environment = environment; dst->logger = logger; dst->type = type; dst->kx = kx;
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

FMI_EXPORT fmi3Status fmi3GetFMUState(fmi3Instance c, fmi3FMUState* FMUstate) {
    ModelInstance* m = c;
    if (!m) return fmi3Error;
    if (!FMUstate) { kx_log(m, fmi3Error, "error", "fmi3GetFMUState: NULL FMUstate pointer"); return fmi3Error; }
    KxSavedState* saved = kx_saved(*FMUstate);
    if (*FMUstate && !saved) { kx_log(m, fmi3Error, "error", "fmi3GetFMUState: *FMUstate is neither NULL nor an FMU state of this FMU"); return fmi3Error; }
    if (!saved) {
        saved = calloc(1, sizeof(KxSavedState));
        if (!saved) { kx_log(m, fmi3Error, "error", "fmi3GetFMUState: out of memory (%lu bytes)", (unsigned long)sizeof(KxSavedState)); return fmi3Error; }
        saved->magic = KX_SAVED_MAGIC;
    }
    memcpy(&saved->instance, m, sizeof(ModelInstance));
    *FMUstate = saved;
    return fmi3OK;
}

FMI_EXPORT fmi3Status fmi3SetFMUState(fmi3Instance c, fmi3FMUState FMUstate) {
    ModelInstance* m = c;
    if (!m) return fmi3Error;
    const KxSavedState* saved = kx_saved(FMUstate);
    if (!saved) { kx_log(m, fmi3Error, "error", "fmi3SetFMUState: %s", FMUstate ? "not an FMU state of this FMU" : "NULL FMUstate"); return fmi3Error; }
    if (saved->instance.type != m->type) {
        kx_log(m, fmi3Error, "error", "fmi3SetFMUState: the state was saved by a %s instance, this one is %s",
               saved->instance.type == INTERFACE_CS ? "Co-Simulation" : "Model Exchange",
               m->type == INTERFACE_CS ? "Co-Simulation" : "Model Exchange");
        return fmi3Error;
    }
    kx_copy_state(m, &saved->instance);
    return fmi3OK;
}

FMI_EXPORT fmi3Status fmi3FreeFMUState(fmi3Instance c, fmi3FMUState* FMUstate) {
    ModelInstance* m = c;
    if (!m) return fmi3Error;
    if (!FMUstate) { kx_log(m, fmi3Error, "error", "fmi3FreeFMUState: NULL FMUstate pointer"); return fmi3Error; }
    KxSavedState* direct = kx_saved(FMUstate);
    if (direct) {   /* given the state instead of a pointer to it (fmusim 0.0.39 does this) */
        kx_log(m, fmi3Warning, "error", "fmi3FreeFMUState was given the FMU state itself instead of a pointer to it; freed it");
        direct->magic = 0;
        free(direct);
        return fmi3OK;
    }
    if (!*FMUstate) return fmi3OK;
    KxSavedState* saved = kx_saved(*FMUstate);
    if (!saved) { kx_log(m, fmi3Error, "error", "fmi3FreeFMUState: *FMUstate is not an FMU state of this FMU"); return fmi3Error; }
    saved->magic = 0;
    free(saved);
    *FMUstate = NULL;
    return fmi3OK;
}

#define KX_STATE_SIZE (sizeof(KxStateHeader) + sizeof(ModelInstance))

FMI_EXPORT fmi3Status fmi3SerializedFMUStateSize(fmi3Instance c, fmi3FMUState FMUstate, size_t* size) {
    ModelInstance* m = c;
    if (!m) return fmi3Error;
    if (!kx_saved(FMUstate) || !size) { kx_log(m, fmi3Error, "error", "fmi3SerializedFMUStateSize: %s", size ? "not an FMU state of this FMU" : "NULL size"); return fmi3Error; }
    *size = KX_STATE_SIZE;
    return fmi3OK;
}

FMI_EXPORT fmi3Status fmi3SerializeFMUState(fmi3Instance c, fmi3FMUState FMUstate, fmi3Byte serializedState[], size_t size) {
    ModelInstance* m = c;
    if (!m) return fmi3Error;
    const KxSavedState* saved = kx_saved(FMUstate);
    if (!saved || !serializedState) { kx_log(m, fmi3Error, "error", "fmi3SerializeFMUState: %s", saved ? "NULL buffer" : "not an FMU state of this FMU"); return fmi3Error; }
    if (size != KX_STATE_SIZE) {
        kx_log(m, fmi3Error, "error", "fmi3SerializeFMUState: buffer of %lu bytes, the state needs %lu (fmi3SerializedFMUStateSize)",
               (unsigned long)size, (unsigned long)KX_STATE_SIZE);
        return fmi3Error;
    }
    KxStateHeader header;
    memset(&header, 0, sizeof header);
    memcpy(header.magic, KX_STATE_MAGIC, sizeof KX_STATE_MAGIC);
    snprintf(header.guid, sizeof header.guid, "%s", KX_GUID);
    header.format = KX_STATE_FORMAT; header.fmi_major = 3; header.instance_size = sizeof(ModelInstance);
    fmi3Byte* body = serializedState + sizeof header;   /* not necessarily aligned: bytes only */
    memcpy(serializedState, &header, sizeof header);
    memcpy(body, &saved->instance, sizeof(ModelInstance));
    memset(body + offsetof(ModelInstance, environment), 0, sizeof(fmi3InstanceEnvironment));
    memset(body + offsetof(ModelInstance, logger), 0, sizeof(fmi3LogMessageCallback));
    memset(body + offsetof(ModelInstance, kx), 0, sizeof(KxEnvironment));
    return fmi3OK;
}

FMI_EXPORT fmi3Status fmi3DeserializeFMUState(fmi3Instance c, const fmi3Byte serializedState[], size_t size, fmi3FMUState* FMUstate) {
    ModelInstance* m = c;
    if (!m) return fmi3Error;
    if (!serializedState || !FMUstate) { kx_log(m, fmi3Error, "error", "fmi3DeserializeFMUState: NULL buffer or FMUstate pointer"); return fmi3Error; }
    KxStateHeader header;
    if (size < sizeof header) { kx_log(m, fmi3Error, "error", "fmi3DeserializeFMUState: %lu bytes are not a serialized state of this FMU", (unsigned long)size); return fmi3Error; }
    memcpy(&header, serializedState, sizeof header);
    if (memcmp(header.magic, KX_STATE_MAGIC, sizeof KX_STATE_MAGIC) != 0 || header.format != KX_STATE_FORMAT || header.fmi_major != 3) {
        kx_log(m, fmi3Error, "error", "fmi3DeserializeFMUState: not a serialized FMI 3.0 state of a kaxan-build FMU (format %u)", (unsigned)KX_STATE_FORMAT);
        return fmi3Error;
    }
    header.guid[sizeof header.guid - 1] = '\0';
    if (strcmp(header.guid, KX_GUID) != 0) {
        kx_log(m, fmi3Error, "error", "fmi3DeserializeFMUState: the state was saved by another FMU (GUID %s, this FMU %s)", header.guid, KX_GUID);
        return fmi3Error;
    }
    if (header.instance_size != sizeof(ModelInstance) || size != KX_STATE_SIZE) {
        kx_log(m, fmi3Error, "error", "fmi3DeserializeFMUState: %lu bytes for an instance of %lu, this binary needs %lu",
               (unsigned long)size, (unsigned long)header.instance_size, (unsigned long)sizeof(ModelInstance));
        return fmi3Error;
    }
    KxSavedState* state = kx_saved(*FMUstate);
    if (*FMUstate && !state) { kx_log(m, fmi3Error, "error", "fmi3DeserializeFMUState: *FMUstate is neither NULL nor an FMU state of this FMU"); return fmi3Error; }
    if (!state) {
        state = calloc(1, sizeof(KxSavedState));
        if (!state) { kx_log(m, fmi3Error, "error", "fmi3DeserializeFMUState: out of memory"); return fmi3Error; }
        state->magic = KX_SAVED_MAGIC;
    }
    memcpy(&state->instance, serializedState + sizeof header, sizeof(ModelInstance));
    state->instance.environment = m->environment; state->instance.logger = m->logger; state->instance.kx = m->kx;
    *FMUstate = state;
    return fmi3OK;
}
