/* ---- kaxan-build patch "fmu-state" (runner/fmi/csrc/fmi2/state.c) ---------------------
   An FMU state is a copy of the ModelInstance, which is plain data (numbers, flags, fixed
   arrays; the patch checks that the model has no String variables, whose owned texts would
   need more). What stays the instance's own and is never saved or restored: the callbacks,
   the lifecycle state, the interface type and KxEnvironment (name, logging). So a field added
   to ModelInstance later is saved and restored without touching this file.
   The serialized form is a KxStateHeader (magic, format, GUID, size of the instance) followed by
   the instance's bytes with the callbacks and the environment zeroed. */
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
    const fmi2CallbackFunctions callbacks = dst->callbacks;
    const enum ModelState state = dst->state;
    const fmi2Type type = dst->type;
    const KxEnvironment environment = dst->kx;
    memmove(dst, src, sizeof(ModelInstance));
    dst->callbacks = callbacks; dst->state = state; dst->type = type; dst->kx = environment;
}

FMI_EXPORT fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate* FMUstate) {
    ModelInstance* m = c;
    if (!m) return fmi2Error;
    if (!FMUstate) { kx_log(m, fmi2Error, "error", "fmi2GetFMUstate: NULL FMUstate pointer"); return fmi2Error; }
    ModelInstance* saved = *FMUstate;
    if (!saved) {
        saved = m->callbacks.allocateMemory(1, sizeof(ModelInstance));
        if (!saved) { kx_log(m, fmi2Error, "error", "fmi2GetFMUstate: out of memory (%lu bytes)", (unsigned long)sizeof(ModelInstance)); return fmi2Error; }
    }
    memcpy(saved, m, sizeof(ModelInstance));
    *FMUstate = saved;
    return fmi2OK;
}

FMI_EXPORT fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate) {
    ModelInstance* m = c;
    if (!m) return fmi2Error;
    if (!FMUstate) { kx_log(m, fmi2Error, "error", "fmi2SetFMUstate: NULL FMUstate"); return fmi2Error; }
    if (m->state == MODEL_INSTANTIATED || m->state == MODEL_INITIALIZATION) {
        kx_log(m, fmi2Error, "error", "fmi2SetFMUstate: restore a state after fmi2ExitInitializationMode (in state %s, "
               "the initialisation would overwrite the restored values)", kx_mode_name(m));
        return fmi2Error;
    }
    kx_copy_state(m, FMUstate);
    return fmi2OK;
}

FMI_EXPORT fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate* FMUstate) {
    ModelInstance* m = c;
    if (!m) return fmi2Error;
    if (!FMUstate) { kx_log(m, fmi2Error, "error", "fmi2FreeFMUstate: NULL FMUstate pointer"); return fmi2Error; }
    if (*FMUstate) m->callbacks.freeMemory(*FMUstate);
    *FMUstate = NULL;
    return fmi2OK;
}

#define KX_STATE_SIZE (sizeof(KxStateHeader) + sizeof(ModelInstance))

FMI_EXPORT fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t* size) {
    ModelInstance* m = c;
    if (!m) return fmi2Error;
    if (!FMUstate || !size) { kx_log(m, fmi2Error, "error", "fmi2SerializedFMUstateSize: NULL FMUstate or size"); return fmi2Error; }
    *size = KX_STATE_SIZE;
    return fmi2OK;
}

FMI_EXPORT fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate, fmi2Byte serializedState[], size_t size) {
    ModelInstance* m = c;
    if (!m) return fmi2Error;
    if (!FMUstate || !serializedState) { kx_log(m, fmi2Error, "error", "fmi2SerializeFMUstate: NULL FMUstate or buffer"); return fmi2Error; }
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
    ModelInstance* body = (ModelInstance*)(void*)(serializedState + sizeof header);
    memcpy(serializedState, &header, sizeof header);
    memcpy(body, FMUstate, sizeof(ModelInstance));
    memset(&body->callbacks, 0, sizeof body->callbacks);
    memset(&body->kx, 0, sizeof body->kx);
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
    ModelInstance* state = *FMUstate;
    if (!state) {
        state = m->callbacks.allocateMemory(1, sizeof(ModelInstance));
        if (!state) { kx_log(m, fmi2Error, "error", "fmi2DeSerializeFMUstate: out of memory"); return fmi2Error; }
    }
    memcpy(state, serializedState + sizeof header, sizeof(ModelInstance));
    state->callbacks = m->callbacks; state->kx = m->kx;
    *FMUstate = state;
    return fmi2OK;
}
