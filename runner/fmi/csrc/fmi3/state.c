/* ---- kaxan-build patch "fmu-state" (runner/fmi/csrc/fmi3/state.c) ---------------------
   An FMU state is a copy of the ModelInstance, which is plain data (numbers, flags, fixed
   arrays; the patch checks that the model has no String variables, whose owned texts would
   need more). What stays the instance's own and is never saved or restored: the logger and
   its environment, the lifecycle state, the interface type and KxEnvironment (logging). So a field added
   to ModelInstance later is saved and restored without touching this file.
   The serialized form is a KxStateHeader (magic, format, GUID, size of the instance) followed by
   the instance's bytes with the logger and the environment zeroed. */
#define KX_STATE_MAGIC "KAXAN-FMU-STATE"
#define KX_STATE_FORMAT 1u

typedef struct {
    char magic[16];
    char guid[48];
    uint32_t format;
    uint32_t fmi_major;
    uint64_t instance_size;
} KxStateHeader;

/* Copy src's FMU state into dst, keeping what is dst's own (see above). */
static void kx_copy_state(ModelInstance* dst, const ModelInstance* src) {
    const fmi3InstanceEnvironment environment = dst->environment;
    const fmi3LogMessageCallback logger = dst->logger;
    const enum ModelState state = dst->state;
    const enum InterfaceType type = dst->type;
    const KxEnvironment kx = dst->kx;
    memmove(dst, src, sizeof(ModelInstance));
    dst->environment = environment; dst->logger = logger; dst->state = state; dst->type = type; dst->kx = kx;
}

FMI_EXPORT fmi3Status fmi3GetFMUState(fmi3Instance c, fmi3FMUState* FMUstate) {
    ModelInstance* m = c;
    if (!m) return fmi3Error;
    if (!FMUstate) { kx_log(m, fmi3Error, "error", "fmi3GetFMUState: NULL FMUstate pointer"); return fmi3Error; }
    ModelInstance* saved = *FMUstate;
    if (!saved) {
        saved = calloc(1, sizeof(ModelInstance));
        if (!saved) { kx_log(m, fmi3Error, "error", "fmi3GetFMUState: out of memory (%lu bytes)", (unsigned long)sizeof(ModelInstance)); return fmi3Error; }
    }
    memcpy(saved, m, sizeof(ModelInstance));
    *FMUstate = saved;
    return fmi3OK;
}

FMI_EXPORT fmi3Status fmi3SetFMUState(fmi3Instance c, fmi3FMUState FMUstate) {
    ModelInstance* m = c;
    if (!m) return fmi3Error;
    if (!FMUstate) { kx_log(m, fmi3Error, "error", "fmi3SetFMUState: NULL FMUstate"); return fmi3Error; }
    if (m->state == MODEL_INSTANTIATED || m->state == MODEL_INITIALIZATION) {
        kx_log(m, fmi3Error, "error", "fmi3SetFMUState: restore a state after fmi3ExitInitializationMode (in state %s, "
               "the initialisation would overwrite the restored values)", kx_mode_name(m));
        return fmi3Error;
    }
    kx_copy_state(m, FMUstate);
    return fmi3OK;
}

FMI_EXPORT fmi3Status fmi3FreeFMUState(fmi3Instance c, fmi3FMUState* FMUstate) {
    ModelInstance* m = c;
    if (!m) return fmi3Error;
    if (!FMUstate) { kx_log(m, fmi3Error, "error", "fmi3FreeFMUState: NULL FMUstate pointer"); return fmi3Error; }
    if (*FMUstate) free(*FMUstate);
    *FMUstate = NULL;
    return fmi3OK;
}

#define KX_STATE_SIZE (sizeof(KxStateHeader) + sizeof(ModelInstance))

FMI_EXPORT fmi3Status fmi3SerializedFMUStateSize(fmi3Instance c, fmi3FMUState FMUstate, size_t* size) {
    ModelInstance* m = c;
    if (!m) return fmi3Error;
    if (!FMUstate || !size) { kx_log(m, fmi3Error, "error", "fmi3SerializedFMUStateSize: NULL FMUstate or size"); return fmi3Error; }
    *size = KX_STATE_SIZE;
    return fmi3OK;
}

FMI_EXPORT fmi3Status fmi3SerializeFMUState(fmi3Instance c, fmi3FMUState FMUstate, fmi3Byte serializedState[], size_t size) {
    ModelInstance* m = c;
    if (!m) return fmi3Error;
    if (!FMUstate || !serializedState) { kx_log(m, fmi3Error, "error", "fmi3SerializeFMUState: NULL FMUstate or buffer"); return fmi3Error; }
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
    ModelInstance* body = (ModelInstance*)(void*)(serializedState + sizeof header);
    memcpy(serializedState, &header, sizeof header);
    memcpy(body, FMUstate, sizeof(ModelInstance));
    body->environment = NULL; body->logger = NULL;
    memset(&body->kx, 0, sizeof body->kx);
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
    ModelInstance* state = *FMUstate;
    if (!state) {
        state = calloc(1, sizeof(ModelInstance));
        if (!state) { kx_log(m, fmi3Error, "error", "fmi3DeserializeFMUState: out of memory"); return fmi3Error; }
    }
    memcpy(state, serializedState + sizeof header, sizeof(ModelInstance));
    state->environment = m->environment; state->logger = m->logger; state->kx = m->kx;
    *FMUstate = state;
    return fmi3OK;
}
